// Absolute trajectory error (Sturm et al., IROS 2012, Eqs. 4-5) after the least-squares
// similarity alignment of Umeyama, "Least-Squares Estimation of Transformation Parameters
// Between Two Point Patterns", IEEE PAMI 13(4), 1991.
#include <riw/core/error.hpp>
#include <riw/slam/trajectory_metrics.hpp>

#include <Eigen/LU>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <string>

namespace riw::slam {

Similarity3 umeyamaAlignment(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
                             bool with_scale) {
  if (source.empty()) throw Error("Umeyama alignment: no points");
  if (source.size() != target.size())
    throw Error("Umeyama alignment: " + std::to_string(source.size()) + " source points but " +
                std::to_string(target.size()) + " target points");
  const double n = static_cast<double>(source.size());

  // Eqs. (34)-(36): means and the variance of the source.
  Eigen::Vector3d mu_x = Eigen::Vector3d::Zero(), mu_y = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < source.size(); ++i) {
    mu_x += source[i];
    mu_y += target[i];
  }
  mu_x /= n;
  mu_y /= n;
  double sigma_x2 = 0;
  // Eq. (38): covariance Sigma_xy = 1/n sum (y_i - mu_y)(x_i - mu_x)^T.
  Eigen::Matrix3d sigma_xy = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < source.size(); ++i) {
    const Eigen::Vector3d dx = source[i] - mu_x;
    sigma_x2 += dx.squaredNorm();
    sigma_xy += (target[i] - mu_y) * dx.transpose();
  }
  sigma_x2 /= n;
  sigma_xy /= n;

  // Eqs. (39)-(40) and (43): R = U S V^T with S = diag(1, 1, -1) when det(U) det(V) < 0, which
  // keeps R a rotation (never a reflection), also when Sigma_xy is rank deficient.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sigma_xy, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d s_diag(1, 1, 1);
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) s_diag(2) = -1;

  Similarity3 S;
  S.rotation = svd.matrixU() * s_diag.asDiagonal() * svd.matrixV().transpose();
  if (with_scale) {
    if (!(sigma_x2 > 0)) throw Error("Umeyama alignment: the source points all coincide, the scale is undefined");
    S.scale = svd.singularValues().dot(s_diag) / sigma_x2;  // Eq. (42): c = tr(D S) / sigma_x^2
  }
  S.translation = mu_y - S.scale * (S.rotation * mu_x);  // Eq. (41)
  return S;
}

AteResult absoluteTrajectoryError(const Trajectory& gt, const Trajectory& est, Alignment alignment) {
  if (gt.empty()) throw Error("trajectory evaluation: the ground truth has no poses");
  if (gt.size() != est.size())
    throw Error("trajectory evaluation: the ground truth has " + std::to_string(gt.size()) +
                " poses, the estimate " + std::to_string(est.size()));
  std::vector<Eigen::Vector3d> p, g;
  p.reserve(est.size());
  g.reserve(gt.size());
  for (size_t i = 0; i < gt.size(); ++i) {
    p.push_back(est[i].translation());
    g.push_back(gt[i].translation());
  }
  AteResult r;
  r.alignment = umeyamaAlignment(p, g, alignment == Alignment::Sim3);
  double sum2 = 0, sum = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    const double e = (g[i] - r.alignment * p[i]).norm();
    sum2 += e * e;
    sum += e;
    r.max_m = std::max(r.max_m, e);
  }
  const double n = static_cast<double>(p.size());
  r.rmse_m = std::sqrt(sum2 / n);
  r.mean_m = sum / n;
  return r;
}

}  // namespace riw::slam
