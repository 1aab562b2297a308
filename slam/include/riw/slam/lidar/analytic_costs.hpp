#pragma once
// The scan-to-map residuals of cost_functors.hpp with hand-derived Jacobians, for the
// registration's inner loop: a keyframe registers ~4,000 correspondences a round, and
// differentiating the quaternion rotation with 7-dimensional jets was most of the solver's time.
// The tests check these Jacobians against the autodiff ones.
//
// Same parameter block [qx, qy, qz, qw, tx, ty, tz] and the same rotation formula as Eigen's
// quaternion * vector (which transformPoint uses), p' = p + 2w (v x p) + 2 v x (v x p) + t with
// q = (v, w); differentiated as written (exact for any q, as autodiff is):
//   d p' / d w = 2 (v x p)
//   d p' / d v = -2w [p]x + 2 ((v . p) I + v p^T - 2 p v^T)
//   d p' / d t = I
// Point-to-line (Eq. 2): r = (p' - a) x (p' - b) / |a - b|  ->  d r / d p' = [b - a]x / |a - b|.
// Point-to-plane (Eq. 3): r = n . p' + d  ->  d r / d p' = n^T.
#include <riw/slam/lidar/cost_functors.hpp>

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace riw::slam::lidar {

/// p' and d p' / d [q; t] (3 x 7, row-major) for the pose block.
inline Eigen::Vector3d transformWithJacobian(const double* pose, const Eigen::Vector3d& p,
                                             Eigen::Matrix<double, 3, 7, Eigen::RowMajor>* jacobian) {
  const Eigen::Vector3d v(pose[0], pose[1], pose[2]);
  const double w = pose[3];
  const Eigen::Vector3d vxp = v.cross(p);
  const Eigen::Vector3d moved = p + 2.0 * w * vxp + 2.0 * v.cross(vxp) + Eigen::Vector3d(pose[4], pose[5], pose[6]);
  if (jacobian) {
    Eigen::Matrix3d p_hat;
    p_hat << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
    jacobian->block<3, 3>(0, 0) =
        -2.0 * w * p_hat + 2.0 * (v.dot(p) * Eigen::Matrix3d::Identity() + v * p.transpose() - 2.0 * p * v.transpose());
    jacobian->col(3) = 2.0 * vxp;
    jacobian->block<3, 3>(0, 4).setIdentity();
  }
  return moved;
}

/// Point-to-line distance vector with its analytic Jacobian.
class PointToLineCost final : public ceres::SizedCostFunction<3, kPoseBlockSize> {
 public:
  PointToLineCost(const Eigen::Vector3d& point, const Eigen::Vector3d& a, const Eigen::Vector3d& b)
      : point_(point), a_(a), b_(b), inv_length_(1.0 / (a - b).norm()) {}

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    Eigen::Matrix<double, 3, 7, Eigen::RowMajor> J;
    const bool want = jacobians && jacobians[0];
    const Eigen::Vector3d p = transformWithJacobian(parameters[0], point_, want ? &J : nullptr);
    Eigen::Map<Eigen::Vector3d> r(residuals);
    r = (p - a_).cross(p - b_) * inv_length_;
    if (want) {
      const Eigen::Vector3d d = (b_ - a_) * inv_length_;
      Eigen::Matrix3d d_hat;
      d_hat << 0, -d.z(), d.y(), d.z(), 0, -d.x(), -d.y(), d.x(), 0;
      Eigen::Map<Eigen::Matrix<double, 3, 7, Eigen::RowMajor>> dr(jacobians[0]);
      dr = d_hat * J;
    }
    return true;
  }

 private:
  Eigen::Vector3d point_, a_, b_;
  double inv_length_;
};

/// Signed point-to-plane distance with its analytic Jacobian.
class PointToPlaneCost final : public ceres::SizedCostFunction<1, kPoseBlockSize> {
 public:
  PointToPlaneCost(const Eigen::Vector3d& point, const Eigen::Vector3d& unit_normal, double offset)
      : point_(point), normal_(unit_normal), offset_(offset) {}

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    Eigen::Matrix<double, 3, 7, Eigen::RowMajor> J;
    const bool want = jacobians && jacobians[0];
    const Eigen::Vector3d p = transformWithJacobian(parameters[0], point_, want ? &J : nullptr);
    residuals[0] = normal_.dot(p) + offset_;
    if (want) {
      Eigen::Map<Eigen::Matrix<double, 1, 7>> dr(jacobians[0]);
      dr = normal_.transpose() * J;
    }
    return true;
  }

 private:
  Eigen::Vector3d point_, normal_;
  double offset_;
};

}  // namespace riw::slam::lidar
