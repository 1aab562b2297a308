#pragma once
// Pinhole camera and the KITTI odometry calibration (calib.txt).
#include <riw/core/se3.hpp>

#include <Eigen/Core>
#include <optional>
#include <string>

namespace riw {

/// Pinhole intrinsics; image size is optional metadata for visibility checks.
struct PinholeCamera {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;

  /// Projects a camera-frame point; nullopt behind the camera (z <= min_depth).
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_cam, double min_depth = 1e-6) const;
  /// Back-projects pixel (u, v) with depth z (along the optical axis).
  Eigen::Vector3d backProject(double u, double v, double depth) const;
  bool inImage(const Eigen::Vector2d& uv, double border = 0.0) const;
  Eigen::Matrix3d K() const;
};

/// KITTI odometry calibration: P0..P3 (3x4 projection of rectified camera i, expressed in the
/// camera-0 frame) and Tr (velodyne -> camera 0).
struct KittiCalibration {
  Matrix34d P[4];
  SE3 T_cam0_velo;

  /// Parses calib.txt; errors name the file and line.
  static KittiCalibration load(const std::string& path);
  /// Writes calib.txt in KITTI's format (%e numbers), atomically.
  void save(const std::string& path) const;

  /// Intrinsics of camera i (P's left 3x3), with the given image size.
  PinholeCamera camera(int i, int width = 0, int height = 0) const;
  /// Pose of camera i's optical centre relative to camera 0: T_cami_cam0 (pure translation
  /// t = K^-1 * P[:,3], as the rectified KITTI cameras share camera 0's orientation).
  SE3 T_cam_cam0(int i) const;
  /// T_cami_velo = T_cami_cam0 * Tr.
  SE3 T_cam_velo(int i) const;
  /// Projects a velodyne point into image i with P_i * Tr (homogeneous); nullopt behind.
  std::optional<Eigen::Vector2d> projectVelodyne(int i, const Eigen::Vector3d& p_velo) const;
};

}  // namespace riw
