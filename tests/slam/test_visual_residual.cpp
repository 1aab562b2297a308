// The photometric residual's building blocks: projection and photometric Jacobians against
// numeric differentiation on every pyramid level, the fast normal-equation accumulation
// against explicit rows, robust weights and the t-distribution scale estimate.
#include "visual_scene.hpp"

#include <riw/core/error.hpp>
#include <riw/slam/visual/direct_alignment.hpp>

#include <gtest/gtest.h>

#include <map>
#include <random>

namespace riw::visual {
namespace {

TEST(VisualResidual, ProjectionJacobianMatchesNumericDifferentiation) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-3, 3), Z(2, 30);
  const double fx = 700, fy = 690;
  auto proj = [&](const Eigen::Vector3d& p) { return Eigen::Vector2d(fx * p.x() / p.z(), fy * p.y() / p.z()); };
  for (int n = 0; n < 50; ++n) {
    const Eigen::Vector3d p(U(rng), U(rng), Z(rng));
    const Eigen::Matrix<double, 2, 6> J = projectionJacobian(p, fx, fy);
    for (int j = 0; j < 6; ++j) {
      Vector6d d = Vector6d::Zero();
      d[j] = 1e-6;
      const Eigen::Vector2d num = (proj(SE3::exp(d) * p) - proj(SE3::exp(-d) * p)) / 2e-6;
      EXPECT_NEAR((J.col(j) - num).norm(), 0.0, 1e-5 * (1 + num.norm())) << "column " << j;
    }
  }
}

struct JacobianFixture {
  scene::Rendered kf, cur;
  KeyframePoints points;
  ImagePyramid kf_pyr, cur_pyr;
  SE3 T_cur_kf;
};

const JacobianFixture& fixture() {
  static const JacobianFixture f = [] {
    JacobianFixture x;
    const SE3 T_world_cur(so3Exp(Eigen::Vector3d(0.004, -0.01, 0.003)), Eigen::Vector3d(0.05, -0.02, 0.2));
    x.kf = scene::render(SE3());
    x.cur = scene::render(T_world_cur);
    x.kf_pyr = ImagePyramid(x.kf.image, 3);
    x.cur_pyr = ImagePyramid(x.cur.image, 3);
    PointSelectionConfig sel;
    sel.max_points = 600;
    x.points = makeKeyframePoints(x.kf_pyr, scene::testCamera(), selectPoints(x.kf_pyr, x.kf.depth, {}, sel));
    x.T_cur_kf = T_world_cur.inverse();
    return x;
  }();
  return f;
}

using RowMap = std::map<std::pair<size_t, int>, double>;
RowMap rowMap(const std::vector<PhotometricRow>& rows) {
  RowMap m;
  for (const auto& r : rows) m[{r.point, r.k}] = r.residual;
  return m;
}

TEST(VisualResidual, PhotometricJacobianMatchesNumericDifferentiationOnEveryLevel) {
  const JacobianFixture& f = fixture();
  // Evaluate slightly off the optimum, with non-trivial affine parameters.
  const SE3 T = SE3::exp((Vector6d() << 0.01, -0.005, 0.02, 0.002, -0.001, 0.0015).finished()) * f.T_cur_kf;
  const AffineBrightness ab{0.05, -3.0};
  const double eps[8] = {1e-3, 1e-3, 1e-3, 1e-4, 1e-4, 1e-4, 1e-4, 1e-2};
  for (int level = 0; level < 3; ++level) {
    const PinholeCamera cam = levelCamera(scene::testCamera(), level);
    const auto rows = evaluatePhotometric(f.cur_pyr, cam, level, f.points, T, ab);
    ASSERT_GT(rows.size(), 1000u);
    for (int j = 0; j < 8; ++j) {
      SE3 Tp = T, Tm = T;
      AffineBrightness abp = ab, abm = ab;
      if (j < 6) {
        Vector6d d = Vector6d::Zero();
        d[j] = eps[j];
        Tp = SE3::exp(d) * T;
        Tm = SE3::exp(-d) * T;
      } else if (j == 6) {
        abp.a += eps[j];
        abm.a -= eps[j];
      } else {
        abp.b += eps[j];
        abm.b -= eps[j];
      }
      const RowMap rp = rowMap(evaluatePhotometric(f.cur_pyr, cam, level, f.points, Tp, abp));
      const RowMap rm = rowMap(evaluatePhotometric(f.cur_pyr, cam, level, f.points, Tm, abm));
      double err2 = 0, norm2 = 0;
      size_t used = 0;
      for (const auto& r : rows) {
        const auto ip = rp.find({r.point, r.k}), im = rm.find({r.point, r.k});
        if (ip == rp.end() || im == rm.end()) continue;
        const double num = (ip->second - im->second) / (2 * eps[j]);
        err2 += (r.jacobian(j) - num) * (r.jacobian(j) - num);
        norm2 += num * num;
        ++used;
      }
      ASSERT_GT(used, rows.size() * 9 / 10);
      // Interpolated central-difference gradients vs the derivative of the bilinear
      // interpolant: equal up to the texture's curvature within a pixel.
      const double rel = std::sqrt(err2 / norm2);
      EXPECT_LT(rel, j >= 6 ? 1e-4 : 0.08) << "level " << level << " parameter " << j;
    }
  }
}

TEST(VisualResidual, NormalEquationsEqualTheSumOverExplicitRows) {
  const JacobianFixture& f = fixture();
  const SE3 T = SE3::exp((Vector6d() << 0.02, 0.01, -0.03, 0.003, 0.002, -0.001).finished()) * f.T_cur_kf;
  const AffineBrightness ab{-0.04, 2.0};
  for (RobustLoss loss : {RobustLoss::kNone, RobustLoss::kHuber, RobustLoss::kTDistribution}) {
    ResidualWeighting w;
    w.loss = loss;
    w.huber_threshold = 6.0;
    w.t_sigma = 7.0;
    for (int level = 0; level < 3; ++level) {
      const PinholeCamera cam = levelCamera(scene::testCamera(), level);
      const NormalEquations ne = accumulateNormalEquations(f.cur_pyr, cam, level, f.points, T, ab, w, 0.1, 6);
      Eigen::Matrix<double, 8, 8> H = Eigen::Matrix<double, 8, 8>::Zero();
      Eigen::Matrix<double, 8, 1> g = Eigen::Matrix<double, 8, 1>::Zero();
      double energy = 0;
      for (const auto& r : evaluatePhotometric(f.cur_pyr, cam, level, f.points, T, ab)) {
        const double wt = residualWeight(w, r.residual);
        H += wt * r.jacobian.transpose() * r.jacobian;
        g += wt * r.jacobian.transpose() * r.residual;
        energy += residualEnergy(w, r.residual);
      }
      EXPECT_LT((ne.H - H).norm(), 1e-4 * H.norm()) << robustLossName(loss) << " level " << level;
      EXPECT_LT((ne.g - g).norm(), 1e-4 * g.norm()) << robustLossName(loss) << " level " << level;
      EXPECT_NEAR(ne.stats.energy, energy, 1e-4 * energy);
      EXPECT_EQ(ne.stats.residuals, ne.stats.visible * kPatternSize);
    }
  }
}

TEST(VisualResidual, OutliersBeyondTheCutoffGetNoWeight) {
  const JacobianFixture& f = fixture();
  const PinholeCamera cam = scene::testCamera();
  ResidualWeighting w;
  w.loss = RobustLoss::kNone;
  w.cutoff = 5.0;
  const SE3 T = SE3::exp((Vector6d() << 0.05, 0, 0, 0, 0, 0).finished()) * f.T_cur_kf;
  const NormalEquations ne = accumulateNormalEquations(f.cur_pyr, cam, 0, f.points, T, {}, w, 0.1, 8);
  size_t inside = 0, outside = 0;
  double energy = 0;
  for (const auto& r : evaluatePhotometric(f.cur_pyr, cam, 0, f.points, T, {})) {
    if (std::abs(r.residual) <= 5.0) {
      ++inside;
      energy += 0.5 * r.residual * r.residual;
    } else {
      ++outside;
      energy += 0.5 * 25.0;  // outliers pay the cutoff's energy
    }
  }
  ASSERT_GT(outside, 100u);
  EXPECT_EQ(ne.stats.residuals, inside);
  EXPECT_EQ(ne.outlier_residuals, outside);
  EXPECT_NEAR(ne.stats.energy, energy, 1e-4 * energy);
  EXPECT_LT(ne.stats.inliers, ne.stats.visible);  // a point needs all 8 under the cutoff here
}

TEST(VisualResidual, RobustWeightsAreTheDerivativesOfTheirEnergies) {
  EXPECT_DOUBLE_EQ(huberWeight(3.0, 9.0), 1.0);
  EXPECT_DOUBLE_EQ(huberWeight(-18.0, 9.0), 0.5);
  EXPECT_DOUBLE_EQ(huberEnergy(18.0, 9.0), 9.0 * (18.0 - 4.5));
  EXPECT_DOUBLE_EQ(tDistributionWeight(0.0, 4.0, 5.0), 6.0 / 5.0);
  EXPECT_DOUBLE_EQ(tDistributionWeight(8.0, 4.0, 5.0), 6.0 / 9.0);
  for (double r : {-30.0, -7.0, -0.5, 0.3, 4.0, 12.0, 50.0}) {
    const double h = 1e-5;
    const double dh = (huberEnergy(r + h, 9.0) - huberEnergy(r - h, 9.0)) / (2 * h);
    EXPECT_NEAR(dh / r, huberWeight(r, 9.0), 1e-6);
    const double dt = (tDistributionEnergy(r + h, 4.0, 5.0) - tDistributionEnergy(r - h, 4.0, 5.0)) / (2 * h);
    EXPECT_NEAR(dt / r, tDistributionWeight(r, 4.0, 5.0), 1e-6);
  }
  EXPECT_EQ(parseRobustLoss("huber"), RobustLoss::kHuber);
  EXPECT_EQ(parseRobustLoss("t"), RobustLoss::kTDistribution);
  EXPECT_THROW(parseRobustLoss("cauchy"), Error);
}

TEST(VisualResidual, TDistributionScaleRecoversTheSamplesScale) {
  // Samples from a t-distribution with nu = 5 and scale 3: the fixed point is the ML scale.
  std::mt19937 rng(7);
  std::student_t_distribution<double> t5(5.0);
  std::vector<float> r(20000);
  for (float& x : r) x = static_cast<float>(3.0 * t5(rng));
  EXPECT_NEAR(estimateTDistributionScale(r.data(), r.size(), 5.0), 3.0, 0.1);
  // Gross outliers barely move it (the plain standard deviation would blow up).
  for (size_t i = 0; i < 1000; ++i) r[i] = 200.0f;
  EXPECT_NEAR(estimateTDistributionScale(r.data(), r.size(), 5.0), 3.0, 0.6);
  EXPECT_EQ(estimateTDistributionScale(nullptr, 0, 5.0, 10.0), 10.0);
}

}  // namespace
}  // namespace riw::visual
