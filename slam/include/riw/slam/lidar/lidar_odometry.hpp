#pragma once
// LiDAR odometry and mapping, LOAM style (Zhang & Singh, RSS 2014), as one small facade:
//   scan -> preprocess (range, NaN, dynamic flag) -> rings -> LOAM features -> voxel filter
//        -> scan-to-map registration (Ceres, deskew in the loop) -> keyframe into local map.
// Odometry and mapping run as one scan-to-map stage per frame (as F-LOAM, Wang et al. 2021),
// seeded with a constant-velocity prediction. Ceres and the map live behind a pimpl.
#include <riw/core/config.hpp>
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>
#include <riw/slam/lidar/features.hpp>
#include <riw/slam/lidar/local_map.hpp>
#include <riw/slam/lidar/preprocess.hpp>
#include <riw/slam/lidar/registration.hpp>

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace riw::slam::lidar {

struct LidarOdometryConfig {
  PreprocessConfig preprocess;
  RingConfig rings;
  SweepTimeConfig sweep;
  /// Off by default: the KITTI odometry scans are already motion-compensated (deskewing them
  /// again raised the frame-to-frame RPE on kitti-mini 01 from 3.0 to 5.1 cm).
  bool deskew = false;
  FeatureConfig features;
  double edge_voxel = 0.4;   // m; voxel filter of the edges fed to the registration
  double plane_voxel = 1.0;  // m; voxel filter of the planar points fed to the registration
  RegistrationConfig registration;
  LocalMapConfig map;
  double keyframe_distance = 0.5;   // m since the last keyframe
  double keyframe_angle_deg = 5.0;  // or degrees since the last keyframe
  size_t min_points = 1000;         // fewer points after preprocessing: near-empty scan
  /// Without a motion prior (the second frame), registration starts from each of these forward
  /// motions (m per frame along the sensor's x axis: standstill to highway speed) and keeps
  /// the result with the most inliers; along a featureless road a single start from standstill
  /// can lock onto the wrong place.
  std::vector<double> initial_forward_motions{0.0, 3.0};

  /// Fills the fields present in `reader` (sections preprocess, rings, sweep, features,
  /// registration, map, plus top-level keys); call reader.finish() afterwards.
  static LidarOdometryConfig fromConfig(ConfigReader reader);
};

/// What happened to one frame.
struct LidarFrameResult {
  size_t index = 0;
  SE3 pose;        // T_world_sensor (world = first frame's sensor frame)
  SE3 prediction;  // constant-velocity prediction used as the initial guess
  size_t input_points = 0, kept_points = 0, dynamic_points = 0;
  size_t edges = 0, planes = 0;              // features fed to the registration
  int edge_matches = 0, plane_matches = 0;   // correspondences in the last round
  int inliers = 0;                           // residuals below inlier_distance at the final pose
  int iterations = 0, solver_iterations = 0;
  bool converged = false;  // registration converged (false also for skipped/empty frames)
  bool keyframe = false;
  bool skipped = false;    // no scan (bad frame): the prediction was used
  bool used_alternative = false;  // an alternative initial guess won (prediction = that guess)
  std::string warning;     // empty when all went well
  std::vector<std::pair<std::string, double>> timings_ms;  // per stage, in order
};

class LidarOdometry {
 public:
  explicit LidarOdometry(const LidarOdometryConfig& config = {});
  ~LidarOdometry();
  LidarOdometry(LidarOdometry&&) noexcept;
  LidarOdometry& operator=(LidarOdometry&&) noexcept;

  /// Registers the next scan (sensor frame; points with `dynamic` set are dropped).
  LidarFrameResult process(const PointCloud& scan);
  /// Registers a scan from an external initial guess T_world_sensor (the pipeline's visual
  /// estimate of a keyframe) instead of the constant-velocity prediction. previous_frame_pose is
  /// the pose of the frame just before this scan (it may not have been processed here): their
  /// difference is the sweep motion used for deskewing. Frames need not be consecutive.
  /// Each of `alternatives` is registered from as well (once a map exists); the result with the
  /// most inliers is kept (LidarFrameResult::used_alternative tells which won).
  LidarFrameResult process(const PointCloud& scan, const SE3& guess, const SE3& previous_frame_pose,
                           const std::vector<SE3>& alternatives = {});
  /// Advances one frame without a scan, with the constant-velocity prediction.
  LidarFrameResult skipFrame(const std::string& reason);

  /// T_world_sensor of every frame so far.
  const std::vector<SE3>& poses() const;
  const LidarOdometryConfig& config() const;
  const LocalMap& map() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace riw::slam::lidar
