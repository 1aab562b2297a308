// riwslam run: odometry on a KITTI-layout sequence, KITTI poses out.
//
//   riwslam run --sequence DIR/sequences/XX --out POSES.txt [--mode visual-lidar|lidar]
//               [--segmenter none|oracle|torchscript|riwnet] [--image-variant image_2_fog]
//               [--map-out DIR] [--config FILE] [--frames A:B] [--skip-bad-frames]
//
// Writes POSES.txt (one KITTI line per frame: T_world_cam0, camera 0 of the first processed
// frame as the world, converted from the LiDAR poses with Tr) and the run report POSES.report.json
// beside it (the extension replaced: out.txt -> out.report.json). A frame that cannot be read
// stops the run: the poses so far go to POSES.txt.partial and no POSES.txt is written;
// --skip-bad-frames instead predicts that frame with constant velocity and goes on. SIGINT /
// SIGTERM (Ctrl-C, kill) stop it the same way, with exit code 130.
//
// Both modes run slam::Pipeline (pipeline_runner.cpp writes the report). The run report (JSON):
// sequence, mode, segmenter, config, image_variant, first_frame, frames, keyframes, wall_time_s,
// frames_per_second, mean_frame_ms; timing_ms: per stage {mean_ms, median_ms, max_ms, count}
// (main thread, plus "load" / "load_wait" of the frame reader; lidar mode adds the odometry's
// "preprocess", "features", "downsample", "registration", "map_update", "total");
// background_timing_ms (segmentation, fusion); dynamic_points; tracking_failures; warnings:
// [{frame, message}]; per_keyframe: [{frame, instances, segmentation_ms, ...}]; per_frame:
// [{frame, keyframe, tracking_ok, visible_ratio, inliers}] (lidar mode: [{frame, keyframe,
// edges, planes, matches, iterations, converged, skipped, total_ms}]). Lidar mode also writes
// edges_per_frame / planes_per_frame / matches_per_frame / iterations {mean, median, max, min},
// converged_frames, skipped_frames and dynamic_points_dropped (oracle).
#include <riw/core/atomic_file.hpp>
#include <riw/core/error.hpp>
#include <riw/datasets/kitti_io.hpp>

#include <spdlog/spdlog.h>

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

/// POSES.txt -> POSES.report.json (any extension replaced; none -> appended).
std::string reportPath(const std::string& out) {
  std::filesystem::path p(out);
  return (p.parent_path() / (p.stem().string() + ".report.json")).string();
}

/// Both modes run the Pipeline (pipeline_runner.hpp): visual-lidar is the DV-LOAM pipeline,
/// lidar runs LiDAR odometry on every frame (segmenter none or oracle: it has no images).
int runMode(const RunOptions& o) {
  if (o.mode == "lidar" && o.segmenter != "none" && o.segmenter != "oracle")
    throw Error("--segmenter " + o.segmenter + " needs images: use --mode visual-lidar");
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
  std::error_code ec;  // a .partial left by an earlier run that stopped is out of date now
  std::filesystem::remove(p.partial_path, ec);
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
        {"lidar", runMode}, {"visual-lidar", runMode}};
    return modes.at(o->mode)(*o);
  };
  return c;
}

}  // namespace riw::app
