#include "compare_report.hpp"

#include <riw/core/plot.hpp>
#include <riw/core/text_table.hpp>
#include <riw/slam/trajectory_metrics.hpp>

#include <algorithm>
#include <cstdio>
#include <functional>
#include <limits>

namespace riw::app {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct CompareColumn {
  std::string header;
  int decimals;
  std::function<double(size_t)> value;  // row index -> value (NaN = n/a)
};

std::string formatRows(const std::vector<std::string>& names, const std::vector<CompareColumn>& columns) {
  std::vector<std::string> headers = {"segmenter"};
  for (const auto& c : columns) headers.push_back(c.header);
  TextTable table(std::move(headers));
  for (size_t i = 0; i < names.size(); ++i) {
    std::vector<std::string> row = {names[i]};
    for (const auto& c : columns) row.push_back(TextTable::number(c.value(i), c.decimals));
    table.addRow(std::move(row));
  }
  return table.render();
}

double pct(const std::optional<MapScore>& m, double slam::MapScores::*field) {
  return m ? 100.0 * (m->scores.*field) : kNaN;
}

/// The stages of all runs' timing_ms (foreground) and background_timing_ms ("bg:" prefix).
std::vector<std::string> stageNames(const std::vector<SegmenterRun>& runs) {
  std::vector<std::string> names;
  auto add = [&](const std::string& n) {
    if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
  };
  for (const char* section : {"timing_ms", "background_timing_ms"})
    for (const auto& r : runs) {
      const nlohmann::json timing = r.run.report.value(section, nlohmann::json::object());
      for (const auto& [stage, stats] : timing.items()) add(std::string(section) == "timing_ms" ? stage : "bg:" + stage);
    }
  return names;
}

double stageMeanMs(const SegmenterRun& r, const std::string& stage) {
  const bool bg = stage.rfind("bg:", 0) == 0;
  const nlohmann::json t = r.run.report.value(bg ? "background_timing_ms" : "timing_ms", nlohmann::json::object());
  const std::string key = bg ? stage.substr(3) : stage;
  if (!t.contains(key) || !t[key].contains("mean_ms")) return kNaN;
  return t[key]["mean_ms"].get<double>();
}

nlohmann::ordered_json mapJson(const std::optional<MapScore>& m) {
  if (!m) return nullptr;
  const slam::MapScores& s = m->scores;
  return {{"file", m->file},         {"voxel_m", m->voxel},          {"map_points", s.map_points},
          {"gt_static", s.gt_static}, {"gt_dynamic", s.gt_dynamic},   {"static_kept", s.static_kept},
          {"dynamic_removed", s.dynamic_removed}, {"SA", 100.0 * s.sa}, {"DA", 100.0 * s.da},
          {"AA", 100.0 * s.aa},       {"HA", 100.0 * s.ha}};
}

}  // namespace

std::string formatCompareTable(const CompareOptions& o, const KittiSequence& seq, const std::vector<SegmenterRun>& runs,
                        const EvalReportInput* eval) {
  std::vector<std::string> names;
  for (const auto& r : runs) names.push_back(r.name);
  const PipelineRunOutput& first = runs.front().run;
  char head[1024];
  std::snprintf(head, sizeof(head), "compare: %s, frames %zu..%zu (%zu), mode %s, images %s\n", seq.directory().c_str(),
                first.first_frame, first.first_frame + first.poses_cam0.size() - 1, first.poses_cam0.size(),
                o.mode.c_str(), o.image_variant.c_str());
  std::string out = head;
  if (eval) {
    std::snprintf(head, sizeof(head),
                  "ground truth: %s (%.1f m); t_err/r_err over %zu segment lengths, RPE1 frame to frame, RPEd over "
                  "%s m, ATE after SE(3) alignment\n",
                  eval->gt_file.c_str(), eval->estimates.front().metrics.gt_length_m, o.lengths_m.size(),
                  TextTable::number(o.rpe_delta_m, 1).c_str());
    out += head;
  } else {
    out += "ground truth: none (no --gt and no poses/" + seq.name() + ".txt): trajectory metrics skipped\n";
  }
  if (seq.hasLabels())
    out += "maps: SA/DA/AA of map_cleaned.pcd vs the labelled scans of the fused keyframes at each run's estimated poses "
           "(tolerance " + TextTable::number(o.map_tolerance, 3) + " m or the map's voxel); *acc = map_accumulated.pcd, "
           "before the OctoMap step; *cam = map_cleaned.pcd vs the ground-truth points inside camera 2's image (what the "
           "image segmenter sees); *raw = map_cleaned.pcd and *full = map_cleaned_full.pcd (every kept fused point) under "
           "DynamicMap_Benchmark's rule (raw ground-truth points, a map point within the tolerance)\n";
  else
    out += "maps: the sequence has no labels/: SA/DA skipped\n";

  std::vector<CompareColumn> cols;
  if (eval) {
    auto m = [eval](size_t i) -> const slam::TrajectoryEvaluation& { return eval->estimates[i].metrics; };
    cols.push_back({"t_err[%]", 4, [m](size_t i) { return m(i).kitti.t_err_percent; }});
    cols.push_back({"r_err[deg/100m]", 4, [m](size_t i) { return m(i).kitti.r_err_deg_per_100m; }});
    cols.push_back({"RPE1 t[m]", 4, [m](size_t i) { return m(i).rpe_frame.trans_rmse_m; }});
    cols.push_back({"RPE1 r[deg]", 4, [m](size_t i) { return m(i).rpe_frame.rot_rmse_deg; }});
    cols.push_back({"RPEd t[m]", 3, [m](size_t i) { return m(i).rpe_delta.trans_rmse_m; }});
    cols.push_back({"ATE[m]", 3, [m](size_t i) { return m(i).ate_se3.rmse_m; }});
  }
  if (seq.hasLabels()) {
    cols.push_back({"SA[%]", 2, [&runs](size_t i) { return pct(runs[i].cleaned, &slam::MapScores::sa); }});
    cols.push_back({"DA[%]", 2, [&runs](size_t i) { return pct(runs[i].cleaned, &slam::MapScores::da); }});
    cols.push_back({"AA[%]", 2, [&runs](size_t i) { return pct(runs[i].cleaned, &slam::MapScores::aa); }});
    cols.push_back({"SAacc[%]", 2, [&runs](size_t i) { return pct(runs[i].accumulated, &slam::MapScores::sa); }});
    cols.push_back({"DAacc[%]", 2, [&runs](size_t i) { return pct(runs[i].accumulated, &slam::MapScores::da); }});
    cols.push_back({"SAcam[%]", 2, [&runs](size_t i) { return pct(runs[i].cleaned_view, &slam::MapScores::sa); }});
    cols.push_back({"DAcam[%]", 2, [&runs](size_t i) { return pct(runs[i].cleaned_view, &slam::MapScores::da); }});
    cols.push_back({"SAraw[%]", 2, [&runs](size_t i) { return pct(runs[i].cleaned_raw_rule, &slam::MapScores::sa); }});
    cols.push_back({"DAraw[%]", 2, [&runs](size_t i) { return pct(runs[i].cleaned_raw_rule, &slam::MapScores::da); }});
    cols.push_back({"SAfull[%]", 2, [&runs](size_t i) { return pct(runs[i].full, &slam::MapScores::sa); }});
    cols.push_back({"DAfull[%]", 2, [&runs](size_t i) { return pct(runs[i].full, &slam::MapScores::da); }});
  }
  cols.push_back({"ms/frame", 1, [&runs](size_t i) { return runs[i].run.mean_frame_ms; }});
  cols.push_back({"keyframes", 0, [&runs](size_t i) { return runs[i].run.report.value("keyframes", kNaN); }});
  out += formatRows(names, cols);

  std::vector<CompareColumn> stages;
  for (const std::string& s : stageNames(runs))
    stages.push_back({s, 2, [&runs, s](size_t i) { return stageMeanMs(runs[i], s); }});
  if (!stages.empty()) {
    out += "mean ms per call of each stage (bg: background thread):\n";
    out += formatRows(names, stages);
  }
  return out;
}

nlohmann::ordered_json compareJson(const CompareOptions& o, const KittiSequence& seq,
                                   const std::vector<SegmenterRun>& runs, const EvalReportInput* eval) {
  nlohmann::ordered_json j;
  j["sequence"] = seq.directory();
  j["mode"] = o.mode;
  j["image_variant"] = o.image_variant;
  j["first_frame"] = runs.front().run.first_frame;
  j["frames"] = runs.front().run.poses_cam0.size();
  nlohmann::ordered_json eval_json;
  if (eval) {
    eval_json = evalJson(*eval);
    j["ground_truth"] = eval_json["ground_truth"];
  } else {
    j["ground_truth"] = nullptr;
  }
  j["config"] = {{"segment_lengths_m", o.lengths_m},
                 {"step_frames", slam::KittiMetricConfig{}.step_frames},
                 {"rpe_delta_m", o.rpe_delta_m},
                 {"map_tolerance_m", o.map_tolerance},
                 {"map_max_range_m", o.map_max_range}};
  const std::vector<std::string> stages = stageNames(runs);
  nlohmann::ordered_json segs = nlohmann::ordered_json::object();
  for (const auto& r : runs) {
    nlohmann::ordered_json s;
    s["dir"] = r.dir;
    if (eval)
      for (const auto& [k, v] : eval_json["estimates"][r.name].items())
        if (k != "file") s[k] = v;
    auto score = [](const std::optional<MapScore>& m, double slam::MapScores::*f) -> nlohmann::ordered_json {
      if (!m) return nullptr;
      return 100.0 * (m->scores.*f);
    };
    s["SA"] = score(r.cleaned, &slam::MapScores::sa);
    s["DA"] = score(r.cleaned, &slam::MapScores::da);
    s["AA"] = score(r.cleaned, &slam::MapScores::aa);
    s["SA_accumulated"] = score(r.accumulated, &slam::MapScores::sa);
    s["DA_accumulated"] = score(r.accumulated, &slam::MapScores::da);
    s["AA_accumulated"] = score(r.accumulated, &slam::MapScores::aa);
    s["SA_camera_view"] = score(r.cleaned_view, &slam::MapScores::sa);
    s["DA_camera_view"] = score(r.cleaned_view, &slam::MapScores::da);
    s["SA_raw_rule"] = score(r.cleaned_raw_rule, &slam::MapScores::sa);
    s["DA_raw_rule"] = score(r.cleaned_raw_rule, &slam::MapScores::da);
    s["SA_full"] = score(r.full, &slam::MapScores::sa);
    s["DA_full"] = score(r.full, &slam::MapScores::da);
    s["map_frames"] = r.fused_frames;
    s["map_cleaned"] = mapJson(r.cleaned);
    s["map_accumulated"] = mapJson(r.accumulated);
    s["map_cleaned_camera_view"] = mapJson(r.cleaned_view);
    s["map_cleaned_raw_rule"] = mapJson(r.cleaned_raw_rule);
    s["map_cleaned_full"] = mapJson(r.full);
    s["mean_frame_ms"] = r.run.mean_frame_ms;
    s["wall_time_s"] = r.run.wall_s;
    s["keyframes"] = r.run.report.value("keyframes", 0);
    nlohmann::ordered_json st = nlohmann::ordered_json::object();
    for (const std::string& stage : stages) st[stage] = stageMeanMs(r, stage);
    s["stage_mean_ms"] = st;
    s["dynamic_points"] = r.run.report.value("dynamic_points", nlohmann::json::object());
    segs[r.name] = s;
  }
  j["segmenters"] = segs;
  return j;
}

void writeTrajectoryPlot(const std::string& path, const std::vector<SegmenterRun>& runs) {
  std::vector<PlotSeries> series;
  for (size_t i = 0; i < runs.size(); ++i) {
    PlotSeries s;
    s.name = runs[i].name;
    s.color = seriesColor(i + 1);
    for (const SE3& T : runs[i].run.poses_cam0) {
      s.x.push_back(T.translation().x());
      s.y.push_back(T.translation().z());
    }
    series.push_back(std::move(s));
  }
  PlotOptions opt;
  opt.title = "Trajectories (top view, no ground truth)";
  opt.x_label = "x [m]";
  opt.y_label = "z [m]";
  opt.equal_aspect = true;
  savePlot(path, series, opt);
}

}  // namespace riw::app
