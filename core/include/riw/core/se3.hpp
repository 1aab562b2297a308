#pragma once
// SO(3)/SE(3) on Eigen, double precision. Tangent vectors are ordered [rho (translation);
// phi (rotation)] for SE(3), following Barfoot, "State Estimation for Robotics" (2017), with
// exp/log of Eqs. (7.82)-(7.85) and the SO(3) Jacobians of Eqs. (7.77)-(7.78).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

namespace riw {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Matrix34d = Eigen::Matrix<double, 3, 4>;

/// Skew-symmetric matrix [v]x with [v]x w = v x w.
Eigen::Matrix3d hat(const Eigen::Vector3d& v);
/// Inverse of hat for a skew-symmetric matrix.
Eigen::Vector3d vee(const Eigen::Matrix3d& m);

/// SO(3) exponential: rotation vector -> rotation matrix (Rodrigues).
Eigen::Matrix3d so3Exp(const Eigen::Vector3d& phi);
/// SO(3) logarithm: rotation matrix -> rotation vector with |phi| <= pi.
Eigen::Vector3d so3Log(const Eigen::Matrix3d& R);
/// Left Jacobian J_l(phi) of SO(3); right Jacobian is J_l(-phi).
Eigen::Matrix3d so3LeftJacobian(const Eigen::Vector3d& phi);
Eigen::Matrix3d so3LeftJacobianInverse(const Eigen::Vector3d& phi);
inline Eigen::Matrix3d so3RightJacobian(const Eigen::Vector3d& phi) { return so3LeftJacobian(-phi); }

/// A rigid transform T = [R t; 0 1], stored as unit quaternion + translation.
class SE3 {
 public:
  SE3() : q_(Eigen::Quaterniond::Identity()), t_(Eigen::Vector3d::Zero()) {}
  SE3(const Eigen::Quaterniond& q, const Eigen::Vector3d& t) : q_(q.normalized()), t_(t) {}
  SE3(const Eigen::Matrix3d& R, const Eigen::Vector3d& t);
  explicit SE3(const Eigen::Matrix4d& T);

  static SE3 identity() { return SE3(); }
  /// exp of xi = [rho; phi].
  static SE3 exp(const Vector6d& xi);
  /// From KITTI's 12 numbers, row-major 3x4 [R|t]; R is re-orthonormalised.
  static SE3 fromKitti(const std::array<double, 12>& row_major);
  static SE3 fromMatrix34(const Matrix34d& m);

  Vector6d log() const;
  SE3 inverse() const;
  SE3 operator*(const SE3& other) const;
  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return q_ * p + t_; }

  const Eigen::Quaterniond& quaternion() const { return q_; }
  Eigen::Matrix3d rotation() const { return q_.toRotationMatrix(); }
  const Eigen::Vector3d& translation() const { return t_; }
  Eigen::Vector3d& translation() { return t_; }
  Eigen::Matrix4d matrix() const;
  Matrix34d matrix34() const;
  std::array<double, 12> toKitti() const;
  Eigen::Isometry3d isometry() const;
  /// 6x6 adjoint Ad(T) with T exp(xi) = exp(Ad(T) xi) T.
  Matrix6d adjoint() const;

 private:
  Eigen::Quaterniond q_;
  Eigen::Vector3d t_;
};

/// Geodesic interpolation: a * exp(s * log(a^-1 b)), s in [0, 1].
SE3 interpolate(const SE3& a, const SE3& b, double s);
/// Rotation angle of R in radians, in [0, pi]; robust near 0 and pi.
double rotationAngle(const Eigen::Matrix3d& R);

/// Templated helpers for Ceres cost functors: transform a point with a quaternion stored as
/// [x, y, z, w] (Eigen's memory order, what ceres::EigenQuaternionManifold expects) and a
/// translation [x, y, z].
template <typename T>
Eigen::Matrix<T, 3, 1> transformPoint(const T* q_xyzw, const T* t, const Eigen::Matrix<T, 3, 1>& p) {
  Eigen::Map<const Eigen::Quaternion<T>> q(q_xyzw);
  Eigen::Map<const Eigen::Matrix<T, 3, 1>> tr(t);
  return q * p + tr;
}

/// Parameter block layout used by all Ceres problems in riwslam: 4 quaternion + 3 translation.
struct PoseParameters {
  double q[4];  // x, y, z, w
  double t[3];
  explicit PoseParameters(const SE3& pose = SE3());
  SE3 toSE3() const;
};

}  // namespace riw
