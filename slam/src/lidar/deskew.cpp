#include <riw/slam/lidar/deskew.hpp>

namespace riw::slam::lidar {

SE3 interpolateMotion(const SE3& motion, double f) {
  const Eigen::Quaterniond identity = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond q = motion.quaternion();
  if (q.w() < 0) q.coeffs() *= -1.0;
  // slerp handles f outside [0, 1] poorly; extrapolate backwards through the inverse.
  const Eigen::Quaterniond qf = f >= 0 ? identity.slerp(f, q) : identity.slerp(-f, q.conjugate());
  return SE3(qf, f * motion.translation());
}

void deskewPoints(const std::vector<Eigen::Vector3f>& points, const std::vector<float>& time, const SE3& motion,
                  double reference, std::vector<Eigen::Vector3d>& out) {
  out.resize(points.size());
  const bool still = motion.translation().squaredNorm() < 1e-12 && std::abs(motion.quaternion().w()) > 1.0 - 1e-12;
  if (still) {
    for (size_t i = 0; i < points.size(); ++i) out[i] = points[i].cast<double>();
    return;
  }
  // Precomputed rotation-vector form: R(f) = exp(f * phi) is exact slerp for a single axis.
  const Eigen::AngleAxisd aa(motion.quaternion());
  const Eigen::Vector3d axis = aa.axis();
  const double angle = aa.angle();
  const Eigen::Vector3d t = motion.translation();
  for (size_t i = 0; i < points.size(); ++i) {
    const double f = static_cast<double>(time[i]) - reference;
    out[i] = Eigen::AngleAxisd(f * angle, axis) * points[i].cast<double>() + f * t;
  }
}

}  // namespace riw::slam::lidar
