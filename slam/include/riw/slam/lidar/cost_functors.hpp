#pragma once
// Ceres cost functors of LOAM's scan-to-map registration (Zhang & Singh 2014, Sec. VI):
// point-to-line distance for edge points (Eq. 2) and point-to-plane distance for planar
// points (Eq. 3). Templated for ceres::AutoDiffCostFunction; no Ceres header needed here.
//
// The pose is one parameter block of 7 doubles: quaternion [x, y, z, w] (Eigen's order, for
// ceres::EigenQuaternionManifold) then translation [x, y, z] (ceres::EuclideanManifold<3>),
// i.e. ceres::ProductManifold<EigenQuaternionManifold, EuclideanManifold<3>>. It maps scan
// points into the map frame: p_map = q * p + t.
#include <riw/core/se3.hpp>

#include <Eigen/Core>

namespace riw::slam::lidar {

constexpr int kPoseBlockSize = 7;

/// Distance from the transformed point to the line through a and b (Eq. 2), as a 3-vector
/// whose norm is the distance: ((p - a) x (p - b)) / |a - b|.
struct PointToLineResidual {
  PointToLineResidual(const Eigen::Vector3d& point, const Eigen::Vector3d& a, const Eigen::Vector3d& b)
      : point_(point), a_(a), b_(b), inv_length_(1.0 / (a - b).norm()) {}

  template <typename T>
  bool operator()(const T* pose, T* residual) const {
    const Eigen::Matrix<T, 3, 1> p = transformPoint(pose, pose + 4, Eigen::Matrix<T, 3, 1>(point_.cast<T>()));
    const Eigen::Matrix<T, 3, 1> cross = (p - a_.cast<T>()).cross(p - b_.cast<T>());
    for (int i = 0; i < 3; ++i) residual[i] = cross[i] * T(inv_length_);
    return true;
  }
  static constexpr int kResiduals = 3;

 private:
  Eigen::Vector3d point_, a_, b_;
  double inv_length_;
};

/// Signed distance from the transformed point to the plane n . x + d = 0 with |n| = 1 (Eq. 3).
struct PointToPlaneResidual {
  PointToPlaneResidual(const Eigen::Vector3d& point, const Eigen::Vector3d& unit_normal, double offset)
      : point_(point), normal_(unit_normal), offset_(offset) {}

  template <typename T>
  bool operator()(const T* pose, T* residual) const {
    const Eigen::Matrix<T, 3, 1> p = transformPoint(pose, pose + 4, Eigen::Matrix<T, 3, 1>(point_.cast<T>()));
    residual[0] = normal_.cast<T>().dot(p) + T(offset_);
    return true;
  }
  static constexpr int kResiduals = 1;

 private:
  Eigen::Vector3d point_, normal_;
  double offset_;
};

/// Writes pose as the 7-double block [qx, qy, qz, qw, tx, ty, tz] and back.
inline void poseToBlock(const SE3& pose, double* block) {
  const Eigen::Quaterniond& q = pose.quaternion();
  block[0] = q.x(), block[1] = q.y(), block[2] = q.z(), block[3] = q.w();
  block[4] = pose.translation().x(), block[5] = pose.translation().y(), block[6] = pose.translation().z();
}
inline SE3 blockToPose(const double* block) {
  return SE3(Eigen::Quaterniond(block[3], block[0], block[1], block[2]), Eigen::Vector3d(block[4], block[5], block[6]));
}

}  // namespace riw::slam::lidar
