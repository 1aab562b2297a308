// riwslam run: odometry on a KITTI-layout sequence, KITTI poses out.
//
//   riwslam run --sequence DIR/sequences/XX --out POSES.txt --mode lidar
//               [--segmenter none|oracle] [--config FILE] [--frames A:B] [--skip-bad-frames]
//
// Writes POSES.txt (one KITTI line per frame: T_world_cam0, camera 0 of the first processed
// frame as the world, converted from the LiDAR poses with Tr) and the run report POSES.report.json
// beside it (the extension replaced: out.txt -> out.report.json). A frame whose scan cannot be
// read stops the run: the poses so far go to POSES.txt.partial and no POSES.txt is written;
// --skip-bad-frames instead predicts that frame with constant velocity and goes on.
//
// The run report (JSON): sequence, mode, segmenter, config, first_frame, frames, wall_time_s,
// frames_per_second; timing_ms: per stage ("load", "preprocess", "features", "downsample",
// "registration", "map_update", "total") {mean_ms, median_ms, max_ms, count};
// edges_per_frame / planes_per_frame / matches_per_frame / iterations: {mean, median, max, min};
// converged_frames, keyframes, skipped_frames, dynamic_points_dropped (oracle); warnings:
// [{frame, message}] (bad frames skipped, near-empty scans, registrations that did not
// converge, each using the constant-velocity prediction); per_frame: [{frame, edges, planes,
// matches, iterations, converged, keyframe, skipped, total_ms}].
//
// Modes: each is one function from options to exit code (runLidar below); "visual-lidar"
// (issue 5) is declared but not available yet.
#include <riw/core/atomic_file.hpp>
#include <riw/core/config.hpp>
#include <riw/core/error.hpp>
#include <riw/core/log.hpp>
#include <riw/core/progress.hpp>
#include <riw/core/timing.hpp>
#include <riw/datasets/kitti_io.hpp>
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/slam/lidar/lidar_odometry.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
#include <map>
#include <memory>

#include "commands.hpp"
#include "pipeline_runner.hpp"

namespace riw::app {
namespace {

struct RunOptions {
  std::string sequence, out, mode = "visual-lidar", segmenter = "none", config, frames;
  std::string image_variant = "image_2", map_out;
  std::vector<std::string> segmenter_options;
  bool skip_bad_frames = false;
  bool progress = true;
};

struct FrameRange {
  size_t begin = 0, end = 0;  // [begin, end)
};

/// "A:B" (frames A..B-1), "A:" (A to the end), ":B", or "" (all).
FrameRange frameRange(const std::string& text, size_t num_frames) {
  const auto [begin, end] = parseFrameRange(text, num_frames);
  return FrameRange{begin, end};
}

/// POSES.txt -> POSES.report.json (any extension replaced; none -> appended).
std::string reportPath(const std::string& out) {
  std::filesystem::path p(out);
  return (p.parent_path() / (p.stem().string() + ".report.json")).string();
}

/// The LiDAR odometry config: the `lidar` section of --config (all defaults without one).
slam::lidar::LidarOdometryConfig loadLidarConfig(const std::string& path) {
  if (path.empty()) return {};
  ConfigReader reader = ConfigReader::fromFile(path);
  auto config = slam::lidar::LidarOdometryConfig::fromConfig(reader.section("lidar"));
  reader.finish();
  return config;
}

/// T_world_cam0 = Tr * T_world_velo * Tr^-1, world = the first frame's camera 0.
std::vector<SE3> toCameraPoses(const std::vector<SE3>& velo_poses, const KittiCalibration& calib) {
  std::vector<SE3> out;
  out.reserve(velo_poses.size());
  const SE3& tr = calib.T_cam0_velo;
  for (const SE3& p : velo_poses) out.push_back(tr * p * tr.inverse());
  return out;
}

nlohmann::json statsJson(std::vector<double> samples) {
  const SampleStats s = computeStats(std::move(samples));
  return {{"mean", s.mean}, {"median", s.median}, {"max", s.max}, {"min", s.min}};
}

struct RunRecord {
  std::vector<slam::lidar::LidarFrameResult> frames;
  StageTimings timings;
  double wall_s = 0;
};

nlohmann::json runReport(const RunOptions& o, const KittiSequence& seq, const FrameRange& range, const RunRecord& rec) {
  std::vector<double> edges, planes, iterations, matches;
  nlohmann::json warnings = nlohmann::json::array(), per_frame = nlohmann::json::array();
  size_t converged = 0, keyframes = 0, skipped = 0, dynamic = 0;
  for (const auto& f : rec.frames) {
    const size_t frame = range.begin + f.index;
    if (!f.skipped) {
      edges.push_back(static_cast<double>(f.edges));
      planes.push_back(static_cast<double>(f.planes));
      iterations.push_back(f.iterations);
      matches.push_back(f.edge_matches + f.plane_matches);
    }
    converged += f.converged, keyframes += f.keyframe, skipped += f.skipped, dynamic += f.dynamic_points;
    if (!f.warning.empty()) warnings.push_back({{"frame", frame}, {"message", f.warning}});
    double total_ms = 0;
    for (const auto& [stage, ms] : f.timings_ms)
      if (stage == "total") total_ms = ms;
    per_frame.push_back({{"frame", frame}, {"edges", f.edges}, {"planes", f.planes},
                         {"matches", f.edge_matches + f.plane_matches}, {"iterations", f.iterations},
                         {"converged", f.converged}, {"keyframe", f.keyframe}, {"skipped", f.skipped},
                         {"total_ms", total_ms}});
  }
  const double n = static_cast<double>(rec.frames.size());
  return {{"sequence", seq.directory()},
          {"mode", o.mode},
          {"segmenter", o.segmenter},
          {"config", o.config},
          {"first_frame", range.begin},
          {"frames", rec.frames.size()},
          {"wall_time_s", rec.wall_s},
          {"frames_per_second", rec.wall_s > 0 ? n / rec.wall_s : 0.0},
          {"timing_ms", rec.timings.toJson()},
          {"edges_per_frame", statsJson(edges)},
          {"planes_per_frame", statsJson(planes)},
          {"matches_per_frame", statsJson(matches)},
          {"iterations", statsJson(iterations)},
          {"converged_frames", converged},
          {"keyframes", keyframes},
          {"skipped_frames", skipped},
          {"dynamic_points_dropped", dynamic},
          {"warnings", warnings},
          {"per_frame", per_frame}};
}

int runVisualLidar(const RunOptions& o);

int runLidar(const RunOptions& o) {
  if (o.segmenter != "none" && o.segmenter != "oracle")
    throw Error("--segmenter " + o.segmenter + " needs images: use --mode visual-lidar");
  if (!o.map_out.empty()) return runVisualLidar(o);  // the pipeline also maps in lidar mode
  const KittiSequence seq = KittiSequence::open(o.sequence);
  const bool oracle = o.segmenter == "oracle";
  if (oracle && !seq.hasLabels())
    throw Error(seq.directory() + ": --segmenter oracle needs SemanticKITTI labels (labels/*.label)");
  const FrameRange range = frameRange(o.frames, seq.size());
  slam::lidar::LidarOdometry odometry(loadLidarConfig(o.config));

  FrameContent content;
  content.labels = oracle;
  RunRecord rec;
  Stopwatch wall;
  Progress progress("run " + seq.name(), range.end - range.begin, o.progress);
  for (size_t i = range.begin; i < range.end; ++i) {
    Stopwatch load_watch;
    Frame frame;
    bool loaded = false;
    try {
      frame = seq.load(i, content);
      loaded = true;
    } catch (const Error& e) {
      if (!o.skip_bad_frames) {
        progress.done();
        const std::string partial = o.out + ".partial";
        kitti::writePoses(partial, toCameraPoses(odometry.poses(), seq.calibration()));
        throw Error(std::string(e.what()) + " (poses of frames " + std::to_string(range.begin) + ".." +
                    std::to_string(i) + " kept in " + partial + "; --skip-bad-frames goes on)");
      }
      rec.frames.push_back(odometry.skipFrame(std::string("bad frame: ") + e.what()));
    }
    if (loaded) {
      const double load_ms = load_watch.elapsedMs();
      if (oracle) slam::lidar::markMovingFromLabels(frame.scan);
      rec.frames.push_back(odometry.process(frame.scan));
      rec.timings.add("load", load_ms);
      for (const auto& [stage, ms] : rec.frames.back().timings_ms) rec.timings.add(stage, ms);
    }
    const auto& result = rec.frames.back();
    if (!result.warning.empty()) spdlog::warn("frame {}: {}", i, result.warning);
    progress.tick();
  }
  progress.done();
  rec.wall_s = wall.elapsedSeconds();

  kitti::writePoses(o.out, toCameraPoses(odometry.poses(), seq.calibration()));
  const std::string report = reportPath(o.out);
  const nlohmann::json j = runReport(o, seq, range, rec);
  writeFileAtomic(report, [&](std::ostream& s) { s << j.dump(2) << "\n"; });
  const auto& total = rec.timings.stats("total");
  spdlog::info("{} frames in {:.1f} s ({:.1f} frames/s, {:.1f} ms/frame odometry); poses: {}; report: {}",
               rec.frames.size(), rec.wall_s, rec.wall_s > 0 ? static_cast<double>(rec.frames.size()) / rec.wall_s : 0.0,
               total.mean, o.out, report);
  return 0;
}

/// The DV-LOAM pipeline (pipeline_runner.hpp); --map-out and image segmenters work here.
int runVisualLidar(const RunOptions& o) {
  PipelineRunOptions p;
  p.sequence = o.sequence;
  p.mode = o.mode;
  p.segmenter = o.segmenter;
  p.segmenter_options = o.segmenter_options;
  p.config = o.config;
  p.frames = o.frames;
  p.image_variant = o.image_variant;
  p.map_out = o.map_out;
  p.partial_path = o.out + ".partial";
  p.skip_bad_frames = o.skip_bad_frames;
  p.progress = o.progress;
  const PipelineRunOutput out = runPipeline(p);
  kitti::writePoses(o.out, out.poses_cam0);
  const std::string report = reportPath(o.out);
  writeFileAtomic(report, [&](std::ostream& s) { s << out.report.dump(2) << "\n"; });
  spdlog::info("{} frames in {:.1f} s ({:.1f} ms/frame); poses: {}; report: {}", out.poses_cam0.size(), out.wall_s,
               out.mean_frame_ms, o.out, report);
  return 0;
}

}  // namespace

Command addRunCommand(CLI::App& root) {
  auto o = std::make_shared<RunOptions>();
  Command c;
  c.cli = root.add_subcommand("run", "Run odometry on a KITTI-layout sequence and write KITTI poses");
  c.cli->add_option("--sequence", o->sequence, "sequence directory (.../sequences/XX)")->required();
  c.cli->add_option("--out", o->out, "output poses (KITTI format); the report goes to <stem>.report.json")->required();
  c.cli->add_option("--mode", o->mode, "visual-lidar (DV-LOAM pipeline) | lidar (LiDAR odometry on every frame)")
      ->check(CLI::IsMember({"lidar", "visual-lidar"}))
      ->capture_default_str();
  c.cli->add_option("--segmenter", o->segmenter,
                    "moving-object segmenter: none | oracle (dataset masks / labels) | torchscript | riwnet")
      ->capture_default_str();
  c.cli->add_option("--segmenter-option", o->segmenter_options, "KEY=VALUE for the segmenter (e.g. model=net.pt)");
  c.cli->add_option("--image-variant", o->image_variant, "image folder to track on (e.g. image_2_fog)")
      ->capture_default_str();
  c.cli->add_option("--map-out", o->map_out,
                    "write maps here (visual-lidar): cleaned PCD/PLY, octomap.bt, removed points, top view, pcd/ scans");
  c.cli->add_option("--config", o->config, "YAML config (section 'lidar': LidarOdometryConfig fields)");
  c.cli->add_option("--frames", o->frames, "frame range A:B (frames A..B-1; A: or :B open-ended)");
  c.cli->add_flag("--skip-bad-frames", o->skip_bad_frames, "predict unreadable frames and go on instead of stopping");
  c.cli->add_flag("!--no-progress", o->progress, "no progress line");
  c.run = [o] {
    static const std::map<std::string, std::function<int(const RunOptions&)>> modes = {
        {"lidar", runLidar}, {"visual-lidar", runVisualLidar}};
    return modes.at(o->mode)(*o);
  };
  return c;
}

}  // namespace riw::app
