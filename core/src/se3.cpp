#include <riw/core/rotation_check.hpp>
#include <riw/core/se3.hpp>

#include <cstdio>

#include <cmath>

namespace riw {

Eigen::Matrix3d hat(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

Eigen::Vector3d vee(const Eigen::Matrix3d& m) { return {m(2, 1), m(0, 2), m(1, 0)}; }

Eigen::Matrix3d so3Exp(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d K = hat(phi);
  if (theta < 1e-8) return Eigen::Matrix3d::Identity() + K + 0.5 * K * K;
  return Eigen::Matrix3d::Identity() + std::sin(theta) / theta * K +
         (1.0 - std::cos(theta)) / (theta * theta) * K * K;
}

Eigen::Vector3d so3Log(const Eigen::Matrix3d& R) {
  // Quaternion route is accurate near 0 and pi alike.
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1.0;
  const Eigen::Vector3d v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;
  const double theta = 2.0 * std::atan2(s, q.w());
  return theta / s * v;
}

Eigen::Matrix3d so3LeftJacobian(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d K = hat(phi);
  if (theta < 1e-6) return Eigen::Matrix3d::Identity() + 0.5 * K + K * K / 6.0;
  const double t2 = theta * theta;
  return Eigen::Matrix3d::Identity() + (1.0 - std::cos(theta)) / t2 * K +
         (theta - std::sin(theta)) / (t2 * theta) * K * K;
}

Eigen::Matrix3d so3LeftJacobianInverse(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d K = hat(phi);
  if (theta < 1e-6) return Eigen::Matrix3d::Identity() - 0.5 * K + K * K / 12.0;
  const double t2 = theta * theta;
  const double c = 1.0 / t2 - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  return Eigen::Matrix3d::Identity() - 0.5 * K + c * K * K;
}

SE3::SE3(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) : q_(Eigen::Quaterniond(R).normalized()), t_(t) {}

SE3::SE3(const Eigen::Matrix4d& T) : SE3(Eigen::Matrix3d(T.block<3, 3>(0, 0)), Eigen::Vector3d(T.block<3, 1>(0, 3))) {}

SE3 SE3::exp(const Vector6d& xi) {
  const Eigen::Vector3d rho = xi.head<3>(), phi = xi.tail<3>();
  return SE3(so3Exp(phi), so3LeftJacobian(phi) * rho);
}

Vector6d SE3::log() const {
  const Eigen::Vector3d phi = so3Log(rotation());
  Vector6d xi;
  xi << so3LeftJacobianInverse(phi) * t_, phi;
  return xi;
}

SE3 SE3::fromKitti(const std::array<double, 12>& v) {
  Matrix34d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = v[r * 4 + c];
  return fromMatrix34(m);
}

std::string rotationDefect(const Eigen::Matrix3d& m, double tolerance) {
  if (!m.allFinite()) return "the rotation block has a non-finite entry";
  const double off = (m * m.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  char buf[96];
  if (off > tolerance) {
    std::snprintf(buf, sizeof buf, "the rotation block is not orthonormal (|R R^T - I| up to %.3g)", off);
    return buf;
  }
  if (m.determinant() < 0) return "the rotation block is a reflection (determinant < 0)";
  return "";
}

SE3 SE3::fromMatrix34(const Matrix34d& m) {
  // Nearest rotation (SVD) so that slightly non-orthonormal %e-printed matrices stay valid.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m.leftCols<3>(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
  if (R.determinant() < 0) {
    Eigen::Matrix3d U = svd.matrixU();
    U.col(2) *= -1.0;
    R = U * svd.matrixV().transpose();
  }
  return SE3(R, m.col(3));
}

SE3 SE3::inverse() const {
  const Eigen::Quaterniond qi = q_.conjugate();
  return SE3(qi, -(qi * t_));
}

SE3 SE3::operator*(const SE3& o) const { return SE3(q_ * o.q_, q_ * o.t_ + t_); }

Eigen::Matrix4d SE3::matrix() const {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.block<3, 3>(0, 0) = rotation();
  T.block<3, 1>(0, 3) = t_;
  return T;
}

Matrix34d SE3::matrix34() const { return matrix().topRows<3>(); }

std::array<double, 12> SE3::toKitti() const {
  const Matrix34d m = matrix34();
  std::array<double, 12> v{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) v[r * 4 + c] = m(r, c);
  return v;
}

Eigen::Isometry3d SE3::isometry() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = rotation();
  T.translation() = t_;
  return T;
}

Matrix6d SE3::adjoint() const {
  const Eigen::Matrix3d R = rotation();
  Matrix6d A = Matrix6d::Zero();
  A.block<3, 3>(0, 0) = R;
  A.block<3, 3>(0, 3) = hat(t_) * R;
  A.block<3, 3>(3, 3) = R;
  return A;
}

SE3 interpolate(const SE3& a, const SE3& b, double s) { return a * SE3::exp(s * (a.inverse() * b).log()); }

double rotationAngle(const Eigen::Matrix3d& R) {
  // KITTI devkit uses acos(max(min(0.5*(trace-1),1),-1)); so3Log is equivalent and stabler.
  return so3Log(R).norm();
}

PoseParameters::PoseParameters(const SE3& pose) {
  const Eigen::Quaterniond& qq = pose.quaternion();
  q[0] = qq.x(); q[1] = qq.y(); q[2] = qq.z(); q[3] = qq.w();
  for (int i = 0; i < 3; ++i) t[i] = pose.translation()[i];
}

SE3 PoseParameters::toSE3() const {
  return SE3(Eigen::Quaterniond(q[3], q[0], q[1], q[2]), Eigen::Vector3d(t[0], t[1], t[2]));
}

}  // namespace riw
