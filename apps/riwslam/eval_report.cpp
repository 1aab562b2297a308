#include "eval_report.hpp"

#include <riw/core/atomic_file.hpp>
#include <riw/core/plot.hpp>
#include <riw/core/text_table.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace riw::app {

namespace {


struct Column {
  std::string header;
  int decimals;
  double (*value)(const slam::TrajectoryEvaluation&);
};

}  // namespace

std::string formatEvalTable(const EvalReportInput& in) {
  std::vector<Column> columns = {
      {"t_err[%]", 4, [](const slam::TrajectoryEvaluation& e) { return e.kitti.t_err_percent; }},
      {"r_err[deg/100m]", 4, [](const slam::TrajectoryEvaluation& e) { return e.kitti.r_err_deg_per_100m; }},
      {"segments", 0, [](const slam::TrajectoryEvaluation& e) { return double(e.kitti.num_segments); }},
      {"RPE1 t[m]", 4, [](const slam::TrajectoryEvaluation& e) { return e.rpe_frame.trans_rmse_m; }},
      {"RPE1 r[deg]", 4, [](const slam::TrajectoryEvaluation& e) { return e.rpe_frame.rot_rmse_deg; }},
      {"RPEd t[m]", 3, [](const slam::TrajectoryEvaluation& e) { return e.rpe_delta.trans_rmse_m; }},
      {"RPEd r[deg]", 3, [](const slam::TrajectoryEvaluation& e) { return e.rpe_delta.rot_rmse_deg; }},
      {"ATE[m]", 3, [](const slam::TrajectoryEvaluation& e) { return e.ate_se3.rmse_m; }},
  };
  if (in.config.with_sim3) {
    columns.push_back({"ATEsim3[m]", 3, [](const slam::TrajectoryEvaluation& e) { return e.ate_sim3.rmse_m; }});
    columns.push_back({"scale", 4, [](const slam::TrajectoryEvaluation& e) { return e.ate_sim3.alignment.scale; }});
  }

  const double length = in.estimates.empty() ? 0.0 : in.estimates.front().metrics.gt_length_m;
  char head[512];
  std::snprintf(head, sizeof(head), "ground truth: %s (%zu poses, %.1f m); RPEd over %s m, ATE after SE(3)%s alignment\n",
                in.gt_file.c_str(), in.gt.size(), length, TextTable::number(in.config.rpe_delta_m, 1).c_str(),
                in.config.with_sim3 ? " and Sim(3)" : "");
  std::string out = head;
  std::vector<std::string> headers = {"estimate"};
  for (const auto& c : columns) headers.push_back(c.header);
  TextTable table(std::move(headers));
  for (const auto& e : in.estimates) {
    std::vector<std::string> row = {e.name};
    for (const auto& c : columns) row.push_back(TextTable::number(c.value(e.metrics), c.decimals));
    table.addRow(std::move(row));
  }
  out += table.render();
  return out;
}

nlohmann::ordered_json evalJson(const EvalReportInput& in) {
  nlohmann::ordered_json j;
  const double length = in.estimates.empty() ? 0.0 : in.estimates.front().metrics.gt_length_m;
  j["ground_truth"] = {{"file", in.gt_file}, {"num_poses", in.gt.size()}, {"length_m", length}};
  j["config"] = {{"segment_lengths_m", in.config.kitti.lengths_m},
                 {"step_frames", in.config.kitti.step_frames},
                 {"rpe_delta_m", in.config.rpe_delta_m},
                 {"sim3", in.config.with_sim3}};
  nlohmann::ordered_json estimates = nlohmann::ordered_json::object();
  for (const auto& e : in.estimates) {
    const slam::TrajectoryEvaluation& m = e.metrics;
    nlohmann::ordered_json o;
    o["file"] = e.file;
    o["t_err_percent"] = m.kitti.t_err_percent;
    o["r_err_deg_per_100m"] = m.kitti.r_err_deg_per_100m;
    o["num_segments"] = m.kitti.num_segments;
    o["rpe_frame_trans_rmse_m"] = m.rpe_frame.trans_rmse_m;
    o["rpe_frame_rot_rmse_deg"] = m.rpe_frame.rot_rmse_deg;
    o["rpe_frame_num_pairs"] = m.rpe_frame.num_pairs;
    o["rpe_delta_trans_rmse_m"] = m.rpe_delta.trans_rmse_m;
    o["rpe_delta_rot_rmse_deg"] = m.rpe_delta.rot_rmse_deg;
    o["rpe_delta_num_pairs"] = m.rpe_delta.num_pairs;
    o["ate_rmse_m"] = m.ate_se3.rmse_m;
    o["ate_mean_m"] = m.ate_se3.mean_m;
    o["ate_max_m"] = m.ate_se3.max_m;
    if (in.config.with_sim3) {
      o["ate_sim3_rmse_m"] = m.ate_sim3.rmse_m;
      o["ate_sim3_scale"] = m.ate_sim3.alignment.scale;
    }
    nlohmann::ordered_json per_length = nlohmann::ordered_json::array();
    for (const auto& a : m.kitti.per_length)
      per_length.push_back({{"length_m", a.length_m},
                            {"num_segments", a.num_segments},
                            {"t_err_percent", a.t_err_percent},
                            {"r_err_deg_per_100m", a.r_err_deg_per_100m}});
    o["per_length"] = per_length;
    estimates[e.name] = o;
  }
  j["estimates"] = estimates;
  return j;
}

std::vector<std::string> writeEvalPlots(const std::string& dir, const EvalReportInput& in) {
  ensureDirectory(dir);
  std::vector<std::string> written;

  // Top view like the devkit's plot_path: x to the right, z (forward) up, equal aspect.
  std::vector<PlotSeries> paths;
  auto topView = [](const std::string& name, const slam::Trajectory& poses, cv::Scalar color) {
    PlotSeries s;
    s.name = name;
    s.color = color;
    for (const SE3& T : poses) {
      s.x.push_back(T.translation().x());
      s.y.push_back(T.translation().z());
    }
    return s;
  };
  paths.push_back(topView("ground truth", in.gt, cv::Scalar(0, 0, 0)));
  for (size_t i = 0; i < in.estimates.size(); ++i)
    paths.push_back(topView(in.estimates[i].name, in.estimates[i].poses, seriesColor(i + 1)));
  PlotOptions top;
  top.title = "Trajectories (top view)";
  top.x_label = "x [m]";
  top.y_label = "z [m]";
  top.equal_aspect = true;
  written.push_back(dir + "/trajectories.png");
  savePlot(written.back(), paths, top);

  // Error versus segment length (devkit *_tl.png / *_rl.png): lines with a marker per length.
  auto errorPlot = [&](const std::string& file, const std::string& title, const std::string& y_label,
                       double slam::KittiLengthAverage::*field) {
    std::vector<PlotSeries> series;
    for (size_t i = 0; i < in.estimates.size(); ++i) {
      PlotSeries line;
      line.name = in.estimates[i].name;
      line.color = seriesColor(i + 1);
      for (const auto& a : in.estimates[i].metrics.kitti.per_length)
        if (a.num_segments >= 3) {
          line.x.push_back(a.length_m);
          line.y.push_back(a.*field);
        }
      PlotSeries dots = line;
      dots.name.clear();
      dots.markers = true;
      series.push_back(line);
      series.push_back(dots);
    }
    PlotOptions opt;
    opt.title = title;
    opt.x_label = "segment length [m]";
    opt.y_label = y_label;
    opt.width = 900;
    opt.height = 500;
    opt.y_from_zero = true;
    written.push_back(dir + "/" + file);
    savePlot(written.back(), series, opt);
  };
  errorPlot("translation_error.png", "Translation error vs segment length", "t_err [%]",
            &slam::KittiLengthAverage::t_err_percent);
  errorPlot("rotation_error.png", "Rotation error vs segment length", "r_err [deg/100m]",
            &slam::KittiLengthAverage::r_err_deg_per_100m);
  return written;
}

}  // namespace riw::app
