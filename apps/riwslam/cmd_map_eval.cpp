// riwslam map-eval: point-wise SA / DA / AA of a cleaned map against SemanticKITTI labels, with
// the DynamicMap_Benchmark's definitions (see riw/slam/map/map_evaluation.hpp).
//   riwslam map-eval --map MAP.pcd --sequence DIR/sequences/XX --poses POSES.txt
//                    [--tolerance 0.05] [--voxel V] [--max-range 50] [--step N] [--frames N]
//                    [--keyframes MAPS/pcd] [--export-gt GT.pcd] [--json]
// The poses file needs a pose for each scored frame (with --frames N: the first N).
// The poses are KITTI camera-0 poses; the map is in the first frame's velodyne frame (as riwslam's maps
// and the DynamicMap_Benchmark's). --keyframes scores against the scans the map was built from.
#include <riw/core/error.hpp>
#include <riw/core/log.hpp>
#include <riw/core/progress.hpp>
#include <riw/datasets/kitti_io.hpp>
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/slam/map/map_evaluation.hpp>
#include <riw/slam/map/map_exporter.hpp>
#include <riw/slam/map/point_file_io.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "commands.hpp"

namespace riw::app {

namespace {

struct MapEvalOptions {
  std::string map, sequence, poses, export_gt, keyframes;
  double tolerance = 0.05;
  double voxel = -1;  // < 0: from the map's "# riwslam voxel_size" comment, else 0
  double max_range = 50.0;
  size_t step = 1;
  size_t frames = 0;  // 0 = all
  bool json = false;
};

struct LoadedMap {
  PointCloud cloud;
  double voxel = 0;  // from the header comment, 0 when absent
};

LoadedMap loadMap(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throwFileError(path, 0, "map file not found");
  LoadedMap m;
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".pcd") {
    slam::PcdFile file = slam::readPcd(path);
    if (file.non_finite_dropped > 0)
      spdlog::warn("map-eval: {}: dropped {} points with non-finite coordinates", baseName(path), file.non_finite_dropped);
    for (const std::string& c : file.comments) {
      std::istringstream is(c);
      std::string a, b;
      double v = 0;
      if (is >> a >> b >> v && a == "riwslam" && b == "voxel_size" && v > 0) m.voxel = v;
    }
    m.cloud = std::move(file.cloud);
  } else {
    m.cloud = slam::readPointFile(path);  // .ply, or an error naming the extension
  }
  if (m.cloud.empty()) throwFileError(path, 0, "map has no points");
  return m;
}

std::string percent(double fraction) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%6.2f %%", 100.0 * fraction);
  return buf;
}

int runMapEval(const MapEvalOptions& opt) {
  const LoadedMap map = loadMap(opt.map);
  // The poses need to cover only the frames scored (--frames, --keyframes), not the whole sequence.
  const KittiSequence seq = KittiSequence::open(opt.sequence, "", false);
  if (!seq.hasLabels())
    throwFileError(seq.directory() + "/labels", 0, "no SemanticKITTI labels (map-eval needs labels/NNNNNN.label)");
  const std::vector<SE3> poses = kitti::readPoses(opt.poses);
  if (poses.empty()) throwFileError(opt.poses, 0, "no poses");
  if (poses.size() > seq.size())
    throwFileError(opt.poses, 0, "has " + std::to_string(poses.size()) + " poses for " + std::to_string(seq.size()) +
                                     " frames");

  slam::MapEvalConfig config;
  config.tolerance = opt.tolerance;
  config.voxel = opt.voxel >= 0 ? opt.voxel : map.voxel;
  config.max_range = opt.max_range;

  const size_t last = opt.frames > 0 ? std::min(opt.frames, seq.size()) : seq.size();
  std::vector<size_t> frames;
  if (!opt.keyframes.empty()) {
    if (!std::filesystem::is_directory(opt.keyframes))
      throwFileError(opt.keyframes, 0, "not a directory (expected MAPS/pcd)");
    frames = slam::MapLayout::scanFrames(opt.keyframes);
    if (frames.empty()) throwFileError(opt.keyframes, 0, "no NNNNNN.pcd scans");
  } else {
    for (size_t i = 0; i < last; i += opt.step) frames.push_back(i);
  }
  slam::GroundTruthMap gt(config);
  const SE3& Tr = seq.calibration().T_cam0_velo;
  FrameContent what;
  what.labels = true;
  Progress progress("map-eval ground truth", frames.size());
  for (const size_t i : frames) {
    if (i >= seq.size()) throwFileError(opt.keyframes, 0, "frame " + std::to_string(i) + " is not in the sequence");
    if (i >= poses.size())
      throwFileError(opt.poses, 0, "has " + std::to_string(poses.size()) + " poses; frame " + std::to_string(i) +
                                       " needs one (score fewer frames with --frames)");
    const Frame frame = seq.load(i, what);
    // riwslam's maps (and the DynamicMap_Benchmark's) live in the first frame's velodyne frame.
    gt.addScan(frame.scan, slam::kittiVelodyneWorldPose(poses[i], Tr));
    progress.tick();
  }
  progress.done();
  const PointCloud truth = gt.points();
  if (!opt.export_gt.empty()) {
    PointCloud labelled = truth;  // the benchmark's gt_cloud.pcd: intensity 1 = dynamic
    for (size_t i = 0; i < labelled.size(); ++i) labelled.intensity[i] = labelled.dynamic[i] ? 1.f : 0.f;
    // With --voxel: one point per voxel and class at the voxel centre.
    slam::writePcd(opt.export_gt, labelled);
  }
  const slam::MapScores s = slam::scoreMap(map.cloud, truth, config, gt.weights());
  if (s.gt_dynamic == 0) spdlog::warn("map-eval: the ground truth has no moving points; DA is undefined (reported 0)");

  if (opt.json) {
    nlohmann::json j = {{"map", opt.map},
                        {"sequence", seq.directory()},
                        {"poses", opt.poses},
                        {"frames_used", gt.numScans()},
                        {"step", opt.step},
                        {"tolerance_m", config.tolerance},
                        {"voxel_m", config.voxel},
                        {"max_range_m", config.max_range},
                        {"map_points", s.map_points},
                        {"gt_static", s.gt_static},
                        {"gt_dynamic", s.gt_dynamic},
                        {"static_kept", s.static_kept},
                        {"dynamic_removed", s.dynamic_removed},
                        {"SA", 100.0 * s.sa},
                        {"DA", 100.0 * s.da},
                        {"AA", 100.0 * s.aa},
                        {"HA", 100.0 * s.ha}};
    std::cout << j.dump(2) << '\n';
  } else {
    std::printf("map-eval: %s (%zu points) vs %s, %zu scans (step %zu)\n", baseName(opt.map).c_str(), s.map_points,
                seq.name().c_str(), gt.numScans(), opt.step);
    if (config.voxel > 0)
      std::printf("ground truth: labelled points within %.1f m; kept = the map has a point in its %.3f m voxel\n",
                  config.max_range, config.voxel);
    else
      std::printf("ground truth: labelled points within %.1f m; kept = a map point within %.3f m\n", config.max_range,
                  config.tolerance);
    std::printf("%-9s %12s %12s %12s\n", "", "gt points", "kept", "removed");
    std::printf("%-9s %12zu %12zu %12zu   SA %s\n", "static", s.gt_static, s.static_kept, s.gt_static - s.static_kept,
                percent(s.sa).c_str());
    std::printf("%-9s %12zu %12zu %12zu   DA %s\n", "dynamic", s.gt_dynamic, s.gt_dynamic - s.dynamic_removed,
                s.dynamic_removed, percent(s.da).c_str());
    std::printf("%-9s %12s %12s %12s   AA %s\n", "", "", "", "", percent(s.aa).c_str());
    std::printf("%-9s %12s %12s %12s   HA %s\n", "", "", "", "", percent(s.ha).c_str());
  }
  std::fflush(stdout);
  return 0;
}

}  // namespace

Command addMapEvalCommand(CLI::App& root) {
  auto opt = std::make_shared<MapEvalOptions>();
  Command c;
  c.cli = root.add_subcommand("map-eval",
                              "Score a cleaned map against SemanticKITTI labels: SA (static kept), DA (dynamic "
                              "removed), AA = sqrt(SA*DA), as the DynamicMap_Benchmark");
  c.cli->add_option("--map", opt->map, "Cleaned map (.pcd or .ply; world frame = the velodyne frame of frame 0, as riwslam's maps)")->required();
  c.cli->add_option("--sequence", opt->sequence, "KITTI sequence directory with velodyne/, labels/, calib.txt")
      ->required();
  c.cli->add_option("--poses", opt->poses, "Poses of the sequence's frames (KITTI format, T_world_cam0)")->required();
  c.cli->add_option("--tolerance", opt->tolerance, "A ground-truth point is kept when a map point is this close (m)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  c.cli->add_option("--voxel", opt->voxel,
                    "Compare on this voxel grid (m; 0 = raw points). Default: the map's '# riwslam voxel_size' "
                    "header comment, else 0")
      ->check(CLI::NonNegativeNumber);
  c.cli->add_option("--max-range", opt->max_range, "Ground-truth points farther from the sensor are dropped (m)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  c.cli->add_option("--step", opt->step, "Use every N-th frame for the ground truth")->capture_default_str()->check(CLI::PositiveNumber);
  c.cli->add_option("--frames", opt->frames, "Use only the first N frames (0 = all)")->capture_default_str();
  c.cli->add_option("--keyframes", opt->keyframes,
                    "Use only the frames whose scans the map was built from: the NNNNNN.pcd names in this folder "
                    "(riwslam run --map-out DIR writes DIR/pcd)");
  c.cli->add_option("--export-gt", opt->export_gt,
                    "Also write the ground-truth set as PCD (intensity 1 = dynamic, the benchmark's gt_cloud.pcd)");
  c.cli->add_flag("--json", opt->json, "Print JSON instead of the table");
  c.run = [opt] { return runMapEval(*opt); };
  return c;
}

}  // namespace riw::app
