#pragma once
// Frame-to-keyframe direct tracking on LiDAR depth (DV-LOAM's visual front end: Wang et al.,
// "DV-LOAM: Direct Visual LiDAR Odometry and Mapping", Remote Sensing 13(16), 2021), the
// facade the pipeline uses:
//   DirectTracker tracker = DirectTracker::forKitti(calib, image_size, config);
//   tracker.setKeyframe(image0, scan0);                 // first keyframe at the origin
//   TrackingResult r = tracker.track(image1);           // constant-velocity initial guess
//   if (selector.decide(r).insert) tracker.setKeyframe(image1, scan1, mask1);
//   WindowRefinement w = tracker.refineWithWindow(r.T_world_cur);   // optional
// A keyframe is always the most recently tracked frame (or the first frame); its pose is the
// tracked pose unless one is given (e.g. after a LiDAR scan-to-map refinement). One tracker
// serves one thread (it keeps the last frame's pyramid and the motion model).
#include <riw/core/camera.hpp>
#include <riw/core/config.hpp>
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>
#include <riw/slam/visual/direct_alignment.hpp>
#include <riw/slam/visual/image_pyramid.hpp>
#include <riw/slam/visual/keyframe_points.hpp>
#include <riw/slam/visual/motion_model.hpp>
#include <riw/slam/visual/point_selection.hpp>
#include <riw/slam/visual/sparse_depth.hpp>

#include <deque>
#include <memory>
#include <optional>
#include <string>

namespace riw::visual {

struct DirectTrackerConfig {
  int pyramid_levels = 5;  // 1241x376 -> 77x23 at the top: converges from ~1 m off
  SparseDepthConfig depth;
  PointSelectionConfig selection;
  DirectAlignmentConfig alignment;
  int window_size = 3;            // keyframes kept for the sliding-window refinement
  int window_coarsest_level = 1;  // the refinement starts at the tracked pose: skip coarse levels
  /// track(image) rejects an estimate this far from the constant-velocity prediction (a car at
  /// 10 Hz changes its motion by a few cm and a fraction of a degree per frame; foggy jam seed 7,
  /// oracle, RPE per frame: 0.5 m / 5 deg 18 cm, 0.25 m / 2 deg 6 cm).
  double max_prediction_deviation_m = 0.25;
  double max_prediction_deviation_deg = 2.0;

  /// Keys: pyramid_levels, window_size, window_coarsest_level, max_prediction_deviation_m,
  /// max_prediction_deviation_deg; sections depth, selection,
  /// alignment (see the component configs).
  void read(ConfigReader& section);
};

struct Keyframe {
  size_t id = 0;        // 0, 1, 2, ... in insertion order
  SE3 T_world_kf;       // camera-to-world pose
  KeyframePoints points;
  cv::Size image_size;
};

struct TrackingResult {
  bool ok = false;           // false: the poses below are the prediction
  std::string failure;       // why not ok
  SE3 T_cur_kf;              // maps keyframe-camera points into the current camera
  SE3 T_world_cur;           // T_world_kf * T_cur_kf^-1
  AffineBrightness affine;   // I_cur ~ exp(a) I_kf + b
  AlignmentStats stats;      // at the finest level: inliers, visible ratio, residuals
  int iterations = 0;
  size_t keyframe_id = 0;
  double time_ms = 0;
};

struct WindowRefinement {
  bool ok = false;
  SE3 T_world_cur;
  std::vector<size_t> keyframe_ids;          // oldest first
  std::vector<AffineBrightness> affine;      // per keyframe
  std::vector<AlignmentStats> per_keyframe;
  AlignmentStats stats;
  int iterations = 0;
  double time_ms = 0;
};

class DirectTracker {
 public:
  /// `camera` with its image size; T_cam_lidar maps scan points into the camera (used by the
  /// scan overloads).
  DirectTracker(const PinholeCamera& camera, const SE3& T_cam_lidar, DirectTrackerConfig config = {});
  /// KITTI: image_2 (camera(2), T_cam_velo(2): P2 carries a baseline offset from camera 0).
  static DirectTracker forKitti(const KittiCalibration& calib, cv::Size image_size, DirectTrackerConfig config = {});

  /// Makes `image` the keyframe, with depth from a CV_32F depth map (0 = none) and an
  /// optional exclusion mask (CV_8U, non-zero = never sample: dilated moving objects).
  /// T_world_kf defaults to the last tracked pose (identity before the first track).
  const Keyframe& setKeyframe(const cv::Mat& image, const cv::Mat& depth, const cv::Mat& exclusion_mask = {},
                              const std::optional<SE3>& T_world_kf = std::nullopt);
  /// The same with depth projected from a LiDAR scan (points flagged dynamic are skipped).
  const Keyframe& setKeyframe(const cv::Mat& image, const PointCloud& scan, const cv::Mat& exclusion_mask = {},
                              const std::optional<SE3>& T_world_kf = std::nullopt);

  /// Adds a keyframe of an earlier frame (the pipeline adds a keyframe once its moving-object
  /// masks arrived, so tracking never runs against unmasked cars): it becomes the tracking
  /// reference; the motion model is untouched (the frame is not the latest one).
  const Keyframe& addKeyframe(const cv::Mat& image, const PointCloud& scan, const cv::Mat& exclusion_mask,
                              const SE3& T_world_kf);
  /// Moves the recent trajectory the motion model holds by a world-frame correction
  /// (T_world_new = correction * T_world_old), e.g. when the keyframe the latest frames hang off
  /// was refined by LiDAR: the prediction then starts from where those frames now are.
  void correctWorld(const SE3& correction);
  /// Restarts the motion model from two poses (e.g. the LiDAR's motion when tracking failed).
  void setMotion(const SE3& T_world_prev, const SE3& T_world_last);

  /// Tracks `image` against the keyframe from an initial guess of T_cur_kf.
  TrackingResult track(const cv::Mat& image, const SE3& T_cur_kf_guess);
  /// Tracks with the constant-velocity guess.
  TrackingResult track(const cv::Mat& image);

  /// Jointly refines the pose of the most recently tracked frame against every keyframe of
  /// the window (fixed keyframe poses, one affine brightness pair per keyframe), starting at
  /// T_world_cur_guess. On success the motion model takes the refined pose.
  WindowRefinement refineWithWindow(const SE3& T_world_cur_guess);

  /// Re-selects the points of window keyframe `keyframe_id` with an exclusion mask and sets its
  /// pose: the pipeline inserts a keyframe at once (tracking goes on against it) and refreshes it
  /// when its moving-object masks and LiDAR refinement arrive. The motion model is untouched
  /// (the keyframe is no longer the latest frame). Returns false when the id left the window.
  bool refreshKeyframe(size_t keyframe_id, const cv::Mat& image, const PointCloud& scan, const cv::Mat& exclusion_mask,
                       const SE3& T_world_kf);

  /// Sets a window keyframe's pose (e.g. after LiDAR refinement). Returns false when the id
  /// has left the window.
  bool setKeyframePose(size_t keyframe_id, const SE3& T_world_kf);

  bool hasKeyframe() const { return !window_.empty(); }
  /// The current keyframe (throws riw::Error without one).
  const Keyframe& keyframe() const;
  const std::deque<std::shared_ptr<Keyframe>>& window() const { return window_; }
  const DirectTrackerConfig& config() const { return config_; }
  const PinholeCamera& camera() const { return camera_; }
  const ConstantVelocityModel& motionModel() const { return motion_; }

 private:
  void checkImage(const cv::Mat& image) const;
  void keepPrediction(TrackingResult& r, const SE3& T_cur_kf_guess, const std::string& why) const;
  const Keyframe& pushKeyframe(const cv::Mat& image, const cv::Mat& depth, const cv::Mat& exclusion_mask,
                               const SE3& T_world_kf);

  PinholeCamera camera_;
  SE3 T_cam_lidar_;
  DirectTrackerConfig config_;
  std::deque<std::shared_ptr<Keyframe>> window_;
  size_t next_id_ = 0;
  ConstantVelocityModel motion_;
  ImagePyramid last_frame_;  // pyramid of the most recently tracked image
  std::optional<SE3> last_pose_;
};

}  // namespace riw::visual
