// The photometric residual's building blocks: projection and photometric Jacobians against
// numeric differentiation on every pyramid level, the fast normal-equation accumulation
// against explicit rows, robust weights and the t-distribution scale estimate.
#include "visual_scene.hpp"

#include <riw/core/error.hpp>
#include <riw/slam/visual/direct_alignment.hpp>

#include <gtest/gtest.h>

#include <algorithm>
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
    // A smooth texture (1 octave, period ~0.6 m): well resolved on all three levels.
    x.kf = scene::render(SE3(), scene::testCamera(), 2, 1);
    x.cur = scene::render(T_world_cur, scene::testCamera(), 2, 1);
    x.kf_pyr = ImagePyramid(x.kf.image, 3);
    x.cur_pyr = ImagePyramid(x.cur.image, 3);
    PointSelectionConfig sel;
    sel.max_points = 600;
    // Away from silhouettes and plane seams (step edges), on every level's pattern support.
    const cv::Mat seams = scene::surfaceBoundaries(x.kf.surface, 16);
    x.points = makeKeyframePoints(x.kf_pyr, scene::testCamera(), selectPoints(x.kf_pyr, x.kf.depth, seams, sel));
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

// Central-difference Jacobian of all residuals with respect to [xi; a; b], keyed by (point, k).
struct NumericColumns {
  std::vector<RowMap> plus, minus;
  double eps[8];
};
NumericColumns numericColumns(const ImagePyramid& cur, const PinholeCamera& cam, int level, const KeyframePoints& pts,
                              const SE3& T, const AffineBrightness& ab, const double (&eps)[8]) {
  NumericColumns n;
  for (int j = 0; j < 8; ++j) {
    n.eps[j] = eps[j];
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
    n.plus.push_back(rowMap(evaluatePhotometric(cur, cam, level, pts, Tp, abp)));
    n.minus.push_back(rowMap(evaluatePhotometric(cur, cam, level, pts, Tm, abm)));
  }
  return n;
}

// Per parameter, sorted: |analytic - numeric| / (|numeric| + floor * the column's rms).
std::vector<std::vector<double>> rowErrors(const std::vector<PhotometricRow>& rows, const NumericColumns& n,
                                           double floor_fraction, bool absolute = false,
                                           std::vector<double>* scale = nullptr) {
  std::vector<std::vector<double>> errs(8);
  for (int j = 0; j < 8; ++j) {
    std::vector<std::pair<double, double>> pairs;
    double norm2 = 0;
    for (const auto& r : rows) {
      const auto ip = n.plus[j].find({r.point, r.k}), im = n.minus[j].find({r.point, r.k});
      if (ip == n.plus[j].end() || im == n.minus[j].end()) continue;
      const double num = (ip->second - im->second) / (2 * n.eps[j]);
      pairs.emplace_back(r.jacobian(j), num);
      norm2 += num * num;
    }
    const double rms = std::sqrt(norm2 / std::max<size_t>(1, pairs.size()));
    double an = 0;
    for (const auto& [a, num] : pairs) {
      errs[j].push_back(std::abs(a - num) / ((absolute ? 0.0 : std::abs(num)) + floor_fraction * rms));
      an += a * num;
    }
    if (scale) scale->push_back(norm2 > 0 ? an / norm2 : 1.0);  // least-squares analytic/numeric
    std::sort(errs[j].begin(), errs[j].end());
  }
  return errs;
}

TEST(VisualResidual, PhotometricJacobianIsExactOnALinearImageOnEveryLevel) {
  // On I = 0.3 u + 0.2 v + 5 the bilinear interpolant's slope equals the interpolated
  // central-difference gradient, so the analytic rows must match numeric differentiation
  // to round-off: this checks the chain image gradient x projection Jacobian and the affine
  // terms exactly, on every level (the ramp stays a ramp, with doubled slope).
  const PinholeCamera cam = scene::testCamera();
  cv::Mat ramp(cam.height, cam.width, CV_32F);
  for (int v = 0; v < ramp.rows; ++v)
    for (int u = 0; u < ramp.cols; ++u) ramp.at<float>(v, u) = 0.3f * u + 0.2f * v + 5.0f;
  const ImagePyramid cur(ramp, 3);
  const JacobianFixture& f = fixture();  // its keyframe points: real 3D points and patterns
  const SE3 T = SE3::exp((Vector6d() << 0.03, -0.02, 0.05, 0.01, -0.02, 0.015).finished());
  const AffineBrightness ab{0.05, -3.0};
  // Steps large enough for float sampling (the ramp is linear: only the projection's own
  // curvature enters the truncation error).
  const double eps[8] = {1e-2, 1e-2, 1e-2, 1e-3, 1e-3, 1e-3, 1e-3, 1e-1};
  for (int level = 0; level < 3; ++level) {
    const PinholeCamera lc = levelCamera(cam, level);
    const auto rows = evaluatePhotometric(cur, lc, level, f.points, T, ab);
    ASSERT_GT(rows.size(), 1000u);
    // Worst row error relative to the column's rms (float sampling noise ~1e-4).
    const auto errs = rowErrors(rows, numericColumns(cur, lc, level, f.points, T, ab, eps), 1.0, true);
    for (int j = 0; j < 8; ++j) {
      ASSERT_GT(errs[j].size(), rows.size() * 9 / 10);
      EXPECT_LT(errs[j].back(), 2e-3) << "level " << level << " parameter " << j;
    }
  }
}

TEST(VisualResidual, PhotometricJacobianMatchesNumericDifferentiationOnTexture) {
  // On a real texture the interpolated central-difference gradient (DSO's choice) is not the
  // slope of the bilinear interpolant: for a sinusoid of period P px the central difference
  // attenuates by sin(w)/w (w = 2 pi / P), the 1-px slope by sin(w/2)/(w/2). The fixture's
  // texture has P ~ 25 px at level 0, ~6 px at level 2, so the agreement loosens with the
  // level as that ratio predicts (0.99 -> ~0.87); the exact check is the linear-image test.
  const JacobianFixture& f = fixture();
  const SE3 T = SE3::exp((Vector6d() << 0.01, -0.005, 0.02, 0.002, -0.001, 0.0015).finished()) * f.T_cur_kf;
  const AffineBrightness ab{0.05, -3.0};
  const double median_tol[3] = {0.03, 0.07, 0.2}, scale_tol[3] = {0.05, 0.12, 0.25};
  for (int level = 0; level < 3; ++level) {
    // Steps moving the image by ~0.3 px at the level.
    const double s = static_cast<double>(1 << level);
    const double eps[8] = {8e-3 * s, 8e-3 * s, 2e-2 * s, 8e-4 * s, 8e-4 * s, 8e-4 * s, 1e-4, 1e-2};
    const PinholeCamera cam = levelCamera(scene::testCamera(), level);
    const auto rows = evaluatePhotometric(f.cur_pyr, cam, level, f.points, T, ab);
    ASSERT_GT(rows.size(), 1000u);
    std::vector<double> scale;
    const auto errs = rowErrors(rows, numericColumns(f.cur_pyr, cam, level, f.points, T, ab, eps), 0.01, false, &scale);
    for (int j = 0; j < 8; ++j) {
      const double p50 = errs[j][errs[j].size() / 2];
      std::printf("level %d parameter %d: median relative row error %.4f, analytic/numeric %.4f\n", level, j, p50,
                  scale[j]);
      EXPECT_LT(p50, median_tol[level]) << "level " << level << " parameter " << j;
      EXPECT_NEAR(scale[j], 1.0, scale_tol[level]) << "level " << level << " parameter " << j;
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
  // 5% gross outliers move it far less than they move the standard deviation (3.9 -> 45).
  for (size_t i = 0; i < 1000; ++i) r[i] = 200.0f;
  double sq = 0;
  for (float x : r) sq += static_cast<double>(x) * x;
  const double stddev = std::sqrt(sq / static_cast<double>(r.size()));
  const double robust = estimateTDistributionScale(r.data(), r.size(), 5.0);
  EXPECT_GT(stddev, 40.0);
  EXPECT_GT(robust, 3.0);
  EXPECT_LT(robust, 4.2);
  EXPECT_EQ(estimateTDistributionScale(nullptr, 0, 5.0, 10.0), 10.0);
}

}  // namespace
}  // namespace riw::visual
