// riwslam compare: the DV-LOAM pipeline once per segmenter on one sequence, one table.
//
//   riwslam compare --sequence DIR/sequences/XX [--gt POSES] [--segmenters none,oracle,...]
//                   [--out DIR] [--mode visual-lidar|lidar] [--config FILE] [--frames A:B]
//                   [--image-variant image_2] [--segmenter-option [NAME:]KEY=VALUE ...]
//                   [--lengths 100,200,...] [--rpe-delta 100] [--no-progress]
//
// Per segmenter: trajectory metrics of `riwslam eval` (KITTI t_err / r_err, RPE, ATE; against
// --gt, default DIR/poses/XX.txt; skipped with a note without ground truth), map scores of
// `riwslam map-eval` (SA / DA / AA; only with labels/) and timing (wall ms per frame and mean ms
// per call of each pipeline stage).
//
// Map scores: the pipeline's maps live in the world frame of the first processed velodyne frame
// and are built with the ESTIMATED poses. The ground truth is therefore the labelled scans of the
// keyframes fused into the map (named by maps/pcd/NNNNNN.pcd) transformed with the same run's estimated
// velodyne poses, so SA / DA measure the cleaning, not the drift. Both map_cleaned.pcd (after
// the OctoMap step) and map_accumulated.pcd (before it: mask + cluster removal only) are scored,
// and map_cleaned.pcd once more against only the ground-truth points inside camera 2's image
// (the image segmenter's view: the LiDAR sees 360 degrees, the camera about 90).
//
// Output layout (every file written atomically):
//   OUT/<segmenter>/poses.txt               KITTI poses (T_world_cam0), one per processed frame
//   OUT/<segmenter>/poses.report.json       the run report of `riwslam run`
//   OUT/<segmenter>/poses.txt.partial       only when a bad frame or SIGINT/SIGTERM stopped that
//                                           run (compare then stops, exit 130 for a signal)
//   OUT/<segmenter>/maps/...                map_exporter.hpp layout (map_cleaned.pcd, ...)
//   OUT/<segmenter>/overlays/mask_NNNNNN.png mask overlays of the first few keyframes with masks
//   OUT/compare.json                        see compareJson() below
//   OUT/compare.txt                         the table (also printed to stdout)
//   OUT/plots/trajectories.png              top view of all estimates (+ ground truth)
//   OUT/plots/translation_error.png         t_err vs segment length (only with ground truth)
//   OUT/plots/rotation_error.png            r_err vs segment length (only with ground truth)
//   OUT/plots/map_topview_<segmenter>.png   copy of maps/map_topview.png
#include <riw/core/atomic_file.hpp>
#include <riw/core/error.hpp>
#include <riw/core/frame_range.hpp>
#include <riw/core/log.hpp>
#include <riw/core/plot.hpp>
#include <riw/core/text_table.hpp>
#include <riw/datasets/kitti_io.hpp>
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/slam/map/map_evaluation.hpp>
#include <riw/slam/map/map_exporter.hpp>
#include <riw/slam/map/point_file_io.hpp>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <sstream>

#include "commands.hpp"
#include "eval_report.hpp"
#include "pipeline_runner.hpp"
#include "segmenters.hpp"

namespace riw::app {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct CompareOptions {
  std::string sequence, gt, out = "compare_out", mode = "visual-lidar", config, frames;
  std::string image_variant = "image_2";
  std::vector<std::string> segmenters{"none", "oracle"};
  std::vector<std::string> segmenter_options;
  std::vector<double> lengths_m{100, 200, 300, 400, 500, 600, 700, 800};
  double rpe_delta_m = 100.0;
  double map_tolerance = 0.05, map_max_range = 50.0;
  int overlays = 4;
  bool skip_bad_frames = false;
  bool progress = true;
};

/// SA / DA / AA of one map file, or nothing when the file is absent.
struct MapScore {
  std::string file;
  slam::MapScores scores;
  double voxel = 0;
};

struct SegmenterRun {
  std::string name, dir;
  PipelineRunOutput run;
  std::vector<size_t> fused_frames;  // the frames whose scans are in the map
  std::optional<MapScore> cleaned, accumulated;
  std::optional<MapScore> cleaned_view;  // map_cleaned.pcd, ground truth inside camera 2's view
  // DynamicMap_Benchmark's rule (raw ground-truth points, kept when a map point lies within
  // --map-tolerance) for the voxel map and the full-resolution map.
  std::optional<MapScore> cleaned_raw_rule, full;
};

/// Segmenter names become directory names: each must be known, unique and path-safe.
void checkSegmenters(const std::vector<std::string>& names) {
  if (names.empty()) throw Error("--segmenters: no segmenter given");
  const SegmenterRegistry registry = makeSegmenterRegistry();
  std::set<std::string> seen;
  for (const std::string& n : names) {
    if (!registry.has(n)) {
      std::string known;
      for (const std::string& k : registry.names()) known += (known.empty() ? "" : ", ") + k;
      throw Error("--segmenters: unknown segmenter '" + n + "' (known: " + known + ")");
    }
    if (!seen.insert(n).second) throw Error("--segmenters: '" + n + "' is listed twice");
  }
}

/// A map file and the voxel size of its "# riwslam voxel_size S" header comment (0 if absent).
std::pair<PointCloud, double> readMap(const std::string& path) {
  slam::PcdFile file = slam::readPcd(path);
  double voxel = 0;
  for (const std::string& c : file.comments) {
    std::istringstream is(c);
    std::string a, b;
    double v = 0;
    if (is >> a >> b >> v && a == "riwslam" && b == "voxel_size" && v > 0) voxel = v;
  }
  return {std::move(file.cloud), voxel};
}

/// The frames whose scans went into the map: the keyframes the fusion step took (the pipeline
/// skips keyframes closer than fusion_min_distance to the last fused one), named by the scans
/// the exporter wrote to maps/pcd/NNNNNN.pcd; all keyframes of the report when that is absent.
std::vector<size_t> fusedFrames(const std::string& map_dir, const PipelineRunOutput& run) {
  std::vector<size_t> frames = slam::MapLayout::scanFrames(map_dir + "/pcd");  // sorted
  if (frames.empty()) {
    for (const auto& k : run.report.at("per_keyframe")) frames.push_back(k.at("frame").get<size_t>());
    std::sort(frames.begin(), frames.end());
  }
  return frames;
}

/// The points of a scan that project into camera 2's image (what an image segmenter sees).
PointCloud inCameraView(const PointCloud& scan, const KittiCalibration& calib, const cv::Size& image) {
  PointCloud out;
  for (size_t i = 0; i < scan.size(); ++i) {
    const auto uv = calib.projectVelodyne(2, scan.xyz[i].cast<double>());
    if (uv && uv->x() >= 0 && uv->y() >= 0 && uv->x() < image.width && uv->y() < image.height) out.push(scan, i);
  }
  return out;
}

/// The labelled scans of the fused keyframes and the run's estimated velodyne poses of them
/// (world = first processed velodyne frame, the maps' frame), read once for all map scores.
struct FusedScans {
  std::vector<PointCloud> scans;
  std::vector<SE3> poses;
};

FusedScans loadFusedScans(const KittiSequence& seq, const PipelineRunOutput& run, const std::vector<size_t>& frames) {
  FusedScans f;
  FrameContent what;
  what.labels = true;
  for (const size_t frame : frames) {
    if (frame < run.first_frame || frame - run.first_frame >= run.poses_velo.size()) continue;
    f.scans.push_back(seq.load(frame, what).scan);
    f.poses.push_back(run.poses_velo[frame - run.first_frame]);
  }
  return f;
}

/// The ground truth of the fused scans; with a non-empty `camera_view`, only the points inside
/// camera 2's image of that size.
slam::GroundTruthMap groundTruthAtEstimate(const FusedScans& fused, const KittiCalibration& calib,
                                           const slam::MapEvalConfig& config, const cv::Size& camera_view) {
  slam::GroundTruthMap gt(config);
  for (size_t i = 0; i < fused.scans.size(); ++i)
    gt.addScan(camera_view.empty() ? fused.scans[i] : inCameraView(fused.scans[i], calib, camera_view), fused.poses[i]);
  return gt;
}

/// How a map is scored: on its own voxel grid (map-eval's default), or by the benchmark's rule.
enum class MapRule { kOwnVoxel, kRawPoints };

std::optional<MapScore> scoreMapFile(const std::string& path, const FusedScans& fused, const KittiCalibration& calib,
                                     const CompareOptions& o, const cv::Size& camera_view = {},
                                     MapRule rule = MapRule::kOwnVoxel) {
  if (!std::filesystem::is_regular_file(path)) return std::nullopt;
  auto [cloud, voxel] = readMap(path);
  slam::MapEvalConfig config;
  config.tolerance = o.map_tolerance;
  config.max_range = o.map_max_range;
  config.voxel = rule == MapRule::kOwnVoxel ? voxel : 0.0;
  const slam::GroundTruthMap gt = groundTruthAtEstimate(fused, calib, config, camera_view);
  MapScore m;
  m.file = path;
  m.voxel = voxel;
  m.scores = slam::scoreMap(cloud, gt, config);
  return m;
}

void checkOptions(const std::vector<std::string>& segmenters, const std::vector<std::string>& items) {
  for (const std::string& s : segmenters) parseSegmenterOptions(segmenterOptionItemsFor(s, items));
  for (const std::string& item : items) {
    const auto colon = item.find(':');
    if (colon != std::string::npos && colon < item.find('=') &&
        std::find(segmenters.begin(), segmenters.end(), item.substr(0, colon)) == segmenters.end())
      throw Error("--segmenter-option '" + item + "': '" + item.substr(0, colon) + "' is not in --segmenters");
  }
}

void copyFileAtomic(const std::string& from, const std::string& to) {
  std::ifstream in(from, std::ios::binary);
  if (!in) throwFileError(from, 0, "cannot read");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  writeBytesAtomic(to, bytes.data(), bytes.size());
}

SegmenterRun runOne(const CompareOptions& o, const KittiSequence& seq, const std::string& name) {
  SegmenterRun r;
  r.name = name;
  r.dir = o.out + "/" + name;
  ensureDirectory(r.dir);
  PipelineRunOptions p;
  p.sequence = o.sequence;
  p.mode = o.mode;
  p.segmenter = name;
  p.segmenter_options = segmenterOptionItemsFor(name, o.segmenter_options);
  p.config = o.config;
  p.frames = o.frames;
  p.image_variant = o.image_variant;
  p.map_out = r.dir + "/maps";
  p.partial_path = r.dir + "/poses.txt.partial";
  p.overlay_dir = o.overlays > 0 ? r.dir + "/overlays" : "";
  p.max_overlays = o.overlays;
  p.skip_bad_frames = o.skip_bad_frames;
  p.progress = o.progress;
  r.run = runPipeline(p);
  kitti::writePoses(r.dir + "/poses.txt", r.run.poses_cam0);
  std::error_code ec;  // a .partial left by an earlier compare that stopped is out of date now
  std::filesystem::remove(p.partial_path, ec);
  writeFileAtomic(r.dir + "/poses.report.json", [&](std::ostream& s) { s << r.run.report.dump(2) << "\n"; });
  if (seq.hasLabels()) {
    r.fused_frames = fusedFrames(p.map_out, r.run);
    const FusedScans fused = loadFusedScans(seq, r.run, r.fused_frames);
    const KittiCalibration& calib = seq.calibration();
    const std::string cleaned = slam::MapLayout::cleanedPcd(p.map_out);
    r.cleaned = scoreMapFile(cleaned, fused, calib, o);
    r.accumulated = scoreMapFile(slam::MapLayout::accumulatedPcd(p.map_out), fused, calib, o);
    if (o.mode == "visual-lidar") r.cleaned_view = scoreMapFile(cleaned, fused, calib, o, seq.imageSize());
    r.cleaned_raw_rule = scoreMapFile(cleaned, fused, calib, o, {}, MapRule::kRawPoints);
    r.full = scoreMapFile(slam::MapLayout::cleanedFullPcd(p.map_out), fused, calib, o, {}, MapRule::kRawPoints);
  }
  spdlog::info("compare: {}: {} frames, {:.1f} ms/frame", name, r.run.poses_cam0.size(), r.run.mean_frame_ms);
  return r;
}

// ---------------------------------------------------------------------------------------------
// Table
// ---------------------------------------------------------------------------------------------

struct Column {
  std::string header;
  int decimals;
  std::function<double(size_t)> value;  // row index -> value (NaN = n/a)
};

std::string formatRows(const std::vector<std::string>& names, const std::vector<Column>& columns) {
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

std::string formatTable(const CompareOptions& o, const KittiSequence& seq, const std::vector<SegmenterRun>& runs,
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

  std::vector<Column> cols;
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

  std::vector<Column> stages;
  for (const std::string& s : stageNames(runs))
    stages.push_back({s, 2, [&runs, s](size_t i) { return stageMeanMs(runs[i], s); }});
  if (!stages.empty()) {
    out += "mean ms per call of each stage (bg: background thread):\n";
    out += formatRows(names, stages);
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// JSON
// ---------------------------------------------------------------------------------------------

nlohmann::ordered_json mapJson(const std::optional<MapScore>& m) {
  if (!m) return nullptr;
  const slam::MapScores& s = m->scores;
  return {{"file", m->file},         {"voxel_m", m->voxel},          {"map_points", s.map_points},
          {"gt_static", s.gt_static}, {"gt_dynamic", s.gt_dynamic},   {"static_kept", s.static_kept},
          {"dynamic_removed", s.dynamic_removed}, {"SA", 100.0 * s.sa}, {"DA", 100.0 * s.da},
          {"AA", 100.0 * s.aa},       {"HA", 100.0 * s.ha}};
}

/// compare.json:
/// {
///   "sequence": str, "mode": str, "image_variant": str, "first_frame": int, "frames": int,
///   "ground_truth": {"file": str, "num_poses": int, "length_m": num} | null,
///   "config": {"segment_lengths_m": [num], "step_frames": int, "rpe_delta_m": num,
///              "map_tolerance_m": num, "map_max_range_m": num},
///   "segmenters": {                      // in --segmenters order
///     NAME: {
///       "dir": str,
///       t_err_percent, r_err_deg_per_100m, num_segments, rpe_*, ate_*, per_length   // as eval --json
///                                                                    // (absent without ground truth)
///       "SA", "DA", "AA": num (percent, map_cleaned.pcd; null without labels),
///       "SA_accumulated", "DA_accumulated", "AA_accumulated": num (map_accumulated.pcd),
///       "SA_raw_rule", "DA_raw_rule": num (map_cleaned.pcd under DynamicMap_Benchmark's rule: raw
///                       ground-truth points, kept when a map point lies within map_tolerance_m),
///       "SA_full", "DA_full": num (map_cleaned_full.pcd, the full-resolution map, same rule),
///       "SA_camera_view", "DA_camera_view": num (map_cleaned.pcd vs the ground-truth points
///                       inside camera 2's image; visual-lidar mode only, else null),
///       "map_frames": [int] (the fused keyframes: the scans in the map and in its ground truth),
///       "map_cleaned": {file, voxel_m, map_points, gt_static, gt_dynamic, static_kept,
///                       dynamic_removed, SA, DA, AA, HA} | null, "map_accumulated", "map_cleaned_camera_view",
///                       "map_cleaned_raw_rule", "map_cleaned_full": same,
///       "mean_frame_ms": num, "wall_time_s": num, "keyframes": int,
///       "stage_mean_ms": {STAGE: num}   // foreground stages, and "bg:STAGE" for background ones
///       "dynamic_points": {mask_removed, cluster_removed, flag_removed, labelled}
///     }
///   }
/// }
/// NaN (e.g. no segment long enough) is written as null.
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

// ---------------------------------------------------------------------------------------------
// Plots
// ---------------------------------------------------------------------------------------------

/// Without ground truth: the estimates' top view only (x right, z forward, as writeEvalPlots).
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

int runCompare(const CompareOptions& o) {
  checkSegmenters(o.segmenters);
  checkOptions(o.segmenters, o.segmenter_options);
  const KittiSequence seq = KittiSequence::open(o.sequence, o.gt);
  const auto [begin, end] = parseFrameRange(o.frames, seq.size());
  if (seq.groundTruth().empty())
    spdlog::warn("compare: {} has no ground truth (poses/{}.txt; see --gt): trajectory metrics are skipped",
                 seq.directory(), seq.name());
  ensureDirectory(o.out);

  std::vector<SegmenterRun> runs;
  for (const std::string& name : o.segmenters) runs.push_back(runOne(o, seq, name));

  // Trajectory metrics on the processed range of the ground truth.
  std::optional<EvalReportInput> eval;
  if (!seq.groundTruth().empty()) {
    eval.emplace();
    eval->gt_file = seq.groundTruthPath();
    eval->config.rpe_delta_m = o.rpe_delta_m;
    eval->config.kitti.lengths_m = o.lengths_m;
    for (const auto& r : runs) {
      const size_t n = r.run.poses_cam0.size();
      if (eval->gt.empty()) {
        // Re-expressed so the first processed frame's camera is the world, as the estimates.
        const SE3 origin_inv = seq.groundTruth()[begin].inverse();
        for (size_t i = begin; i < begin + n; ++i) eval->gt.push_back(origin_inv * seq.groundTruth()[i]);
      }
      if (n != eval->gt.size()) throw Error("compare: " + r.name + " returned " + std::to_string(n) + " poses for " +
                                            std::to_string(eval->gt.size()) + " frames");
      EvaluatedEstimate e;
      e.name = r.name;
      e.file = r.dir + "/poses.txt";
      e.poses = r.run.poses_cam0;
      e.metrics = slam::evaluateTrajectory(eval->gt, e.poses, eval->config);
      eval->estimates.push_back(std::move(e));
    }
    if (eval->estimates.front().metrics.kitti.num_segments == 0)
      spdlog::warn("compare: the ground truth is {:.1f} m long, shorter than the shortest segment length: t_err and "
                   "r_err are n/a (see --lengths)",
                   eval->estimates.front().metrics.gt_length_m);
  }
  (void)end;

  const std::string plots = o.out + "/plots";
  ensureDirectory(plots);
  if (eval)
    writeEvalPlots(plots, *eval);
  else
    writeTrajectoryPlot(plots + "/trajectories.png", runs);
  for (const auto& r : runs) {
    const std::string top = slam::MapLayout::topView(r.dir + "/maps");
    if (std::filesystem::is_regular_file(top)) copyFileAtomic(top, plots + "/map_topview_" + r.name + ".png");
  }

  const EvalReportInput* ev = eval ? &*eval : nullptr;
  const std::string table = formatTable(o, seq, runs, ev);
  writeFileAtomic(o.out + "/compare.txt", [&](std::ostream& s) { s << table; });
  const nlohmann::ordered_json j = compareJson(o, seq, runs, ev);
  writeFileAtomic(o.out + "/compare.json", [&](std::ostream& s) { s << j.dump(2) << "\n"; });
  std::cout << table;
  std::cout.flush();
  spdlog::info("compare: wrote {}/compare.txt, compare.json and plots/", o.out);
  return 0;
}

}  // namespace

Command addCompareCommand(CLI::App& root) {
  auto o = std::make_shared<CompareOptions>();
  Command c;
  c.cli = root.add_subcommand("compare",
                              "Run the pipeline once per segmenter and compare trajectory metrics, map cleaning "
                              "(SA/DA/AA) and timing in one table, JSON and plots");
  c.cli->add_option("--sequence", o->sequence, "sequence directory (.../sequences/XX)")->required();
  c.cli->add_option("--gt", o->gt, "ground-truth poses (KITTI format; default: the sequence's poses/XX.txt)");
  c.cli->add_option("--segmenters", o->segmenters, "comma-separated segmenters to compare (none, oracle, torchscript, ...)")
      ->delimiter(',')
      ->capture_default_str();
  c.cli->add_option("--out", o->out, "output directory (per segmenter: poses, report, maps, overlays; compare.*, plots/)")
      ->capture_default_str();
  c.cli->add_option("--mode", o->mode, "visual-lidar (DV-LOAM pipeline) | lidar")
      ->check(CLI::IsMember({"lidar", "visual-lidar"}))
      ->capture_default_str();
  c.cli->add_option("--config", o->config, "YAML pipeline config (as riwslam run)");
  c.cli->add_option("--frames", o->frames, "frame range A:B (frames A..B-1; A: or :B open-ended)");
  c.cli->add_option("--image-variant", o->image_variant, "image folder to track on (e.g. image_2_fog)")
      ->capture_default_str();
  c.cli->add_option("--segmenter-option", o->segmenter_options, "KEY=VALUE for every segmenter, or NAME:KEY=VALUE for segmenter NAME only (e.g. torchscript:model=net.pt)");
  c.cli->add_option("--lengths", o->lengths_m,
                    "segment lengths of the KITTI metric, metres, comma separated (shorter ones suit short sequences)")
      ->delimiter(',')
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  c.cli->add_option("--rpe-delta", o->rpe_delta_m, "path distance of the distance-based RPE, metres")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  c.cli->add_option("--map-tolerance", o->map_tolerance, "SA/DA: a ground-truth point is kept when a map point is this close (m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  c.cli->add_option("--map-max-range", o->map_max_range, "SA/DA: ground-truth points farther from the sensor are dropped (m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  c.cli->add_option("--overlays", o->overlays, "mask overlays written per segmenter (keyframes with masks)")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  c.cli->add_flag("--skip-bad-frames", o->skip_bad_frames, "predict unreadable frames and go on instead of stopping");
  c.cli->add_flag("!--no-progress", o->progress, "no progress line");
  c.run = [o] { return runCompare(*o); };
  return c;
}

}  // namespace riw::app
