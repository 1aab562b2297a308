#pragma once
// Building blocks of the photometric error (DSO, Engel et al., "Direct Sparse Odometry",
// TPAMI 2018): the 8-pixel residual pattern, robust IRLS weights, and the projection
// Jacobian with respect to an SE(3) perturbation.
//
// Residual of pattern pixel k of keyframe point i observed in the current frame (cf. DSO
// Eq. 4 with the keyframe as the photometric reference, a_ref = b_ref = 0):
//   r_ik = I_cur[ pi(T_cur_kf * X_i) + o_k ] - (exp(a) * I_kf[ x_i + o_k ] + b)
// The pattern offsets o_k are applied as fixed pixel offsets around the projected centre in
// both images (DSO makes the same approximation in its Jacobians, which it evaluates at the
// centre only); with it the Jacobian of all 8 residuals shares the centre's projection
// Jacobian and the analytic derivative below is exact for this cost.
#include <riw/core/se3.hpp>

#include <Eigen/Core>
#include <cmath>
#include <string>

namespace riw::visual {

constexpr int kPatternSize = 8;
/// Offsets keep every pattern pixel within this many pixels of the centre.
constexpr int kPatternPadding = 2;
/// DSO's 8-pixel residual pattern ("8 for SSE efficiency": a diamond with its centre).
constexpr int kPattern[kPatternSize][2] = {{0, -2}, {-1, -1}, {1, -1}, {-2, 0}, {0, 0}, {2, 0}, {-1, 1}, {0, 2}};

/// Robust cost for the photometric residuals, applied by iteratively re-weighted least squares.
enum class RobustLoss {
  kNone,           // plain least squares
  kHuber,          // Huber norm, DSO Eq. 4 (||.||_gamma), threshold in intensity units
  kTDistribution,  // Student-t weights of Kerl, Sturm, Cremers, "Robust Odometry Estimation
                   // for RGB-D Cameras", ICRA 2013 (nu = 5 there), scale estimated from data
};
/// "none" | "huber" | "t" (also "student-t", "t-distribution"); throws riw::Error otherwise.
RobustLoss parseRobustLoss(const std::string& name);
std::string robustLossName(RobustLoss loss);

/// Huber IRLS weight: 1 for |r| <= k, k / |r| beyond.
inline double huberWeight(double r, double k) {
  const double a = std::abs(r);
  return a <= k ? 1.0 : k / a;
}
/// Huber energy rho(r): r^2/2 inside, k(|r| - k/2) outside (rho'(r)/r = huberWeight).
inline double huberEnergy(double r, double k) {
  const double a = std::abs(r);
  return a <= k ? 0.5 * r * r : k * (a - 0.5 * k);
}
/// Student-t IRLS weight (Kerl et al. 2013): (nu + 1) / (nu + (r / sigma)^2).
inline double tDistributionWeight(double r, double sigma, double nu) {
  const double s = r / sigma;
  return (nu + 1.0) / (nu + s * s);
}
/// The matching energy, rho(r) = (nu + 1) sigma^2 / 2 * log(1 + r^2 / (nu sigma^2)), whose
/// rho'(r) / r is tDistributionWeight.
inline double tDistributionEnergy(double r, double sigma, double nu) {
  return 0.5 * (nu + 1.0) * sigma * sigma * std::log1p(r * r / (nu * sigma * sigma));
}
/// Scale of the t-distribution by Kerl et al.'s fixed-point iteration:
/// sigma^2 = 1/n sum_i r_i^2 (nu + 1) / (nu + (r_i / sigma)^2). Returns `fallback` for no data.
double estimateTDistributionScale(const float* residuals, size_t n, double nu, double fallback = 10.0,
                                  int iterations = 10);

/// d pi(exp(xi) p) / d xi at xi = 0 for the pinhole projection, xi = [rho; phi] (se3.hpp's
/// order, left perturbation T <- exp(xi) T): d p / d xi = [I | -[p]x] (Barfoot Eq. 7.96) times
/// d pi / d p = [fx/z, 0, -fx x/z^2; 0, fy/z, -fy y/z^2].
inline Eigen::Matrix<double, 2, 6> projectionJacobian(const Eigen::Vector3d& p, double fx, double fy) {
  const double iz = 1.0 / p.z(), x = p.x() * iz, y = p.y() * iz;
  Eigen::Matrix<double, 2, 6> J;
  J << fx * iz, 0, -fx * x * iz, -fx * x * y, fx * (1 + x * x), -fx * y,  //
      0, fy * iz, -fy * y * iz, -fy * (1 + y * y), fy * x * y, fy * x;
  return J;
}

}  // namespace riw::visual
