#pragma once
// Runs the DV-LOAM pipeline over a KITTI-layout sequence: loading, progress, bad frames,
// maps and the run report. Shared by `riwslam run` (visual-lidar mode) and `riwslam compare`.
#include <riw/core/se3.hpp>
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/slam/pipeline/pipeline.hpp>

#include <nlohmann/json.hpp>

#include <memory>
#include <string>
#include <vector>

namespace riw::app {

struct PipelineRunOptions {
  std::string sequence;                      // .../sequences/XX
  std::string mode = "visual-lidar";         // visual-lidar | lidar
  std::string segmenter = "none";
  std::vector<std::string> segmenter_options;  // KEY=VALUE
  std::string config;                        // YAML file (sections of PipelineConfig)
  std::string frames;                        // A:B
  std::string image_variant = "image_2";     // e.g. image_2_fog
  std::string map_out;                       // directory for maps ("" = none)
  std::string partial_path;                  // where poses go when a bad frame or a signal stops the run
  std::string overlay_dir;                   // mask overlays of a few keyframes ("" = none)
  int max_overlays = 4;
  bool skip_bad_frames = false;
  bool progress = true;
};

struct PipelineRunOutput {
  std::vector<SE3> poses_cam0;   // KITTI convention, one per processed frame
  std::vector<SE3> poses_velo;   // world = velodyne frame of the first processed frame
  size_t first_frame = 0;
  nlohmann::json report;         // the run report
  double wall_s = 0;
  double mean_frame_ms = 0;      // wall time per frame, background work included
};

/// The pipeline config from a YAML file (all defaults for ""), mode overridden by `mode`.
slam::PipelineConfig loadPipelineConfig(const std::string& path, const std::string& mode);

/// Runs the pipeline. On a bad frame without skip_bad_frames, writes the poses so far to
/// options.partial_path (when set) and throws riw::Error naming the file; on SIGINT/SIGTERM
/// the same, throwing app::Interrupted (exit 130).
PipelineRunOutput runPipeline(const PipelineRunOptions& options);

/// Mask overlay: the image with instances tinted and removed LiDAR points drawn.
cv::Mat renderMaskOverlay(const cv::Mat& image, const InstanceMasks& masks);

}  // namespace riw::app
