// The registration's hand-derived Jacobians against Ceres autodiff of the same residuals, on
// unit and non-unit quaternions (the solver may evaluate off the unit sphere between steps),
// and the residual values against the hand-computed cases of test_lidar_residuals.cpp.
#include <riw/slam/lidar/analytic_costs.hpp>

#include <ceres/autodiff_cost_function.h>
#include <gtest/gtest.h>

#include <array>

namespace riw::slam::lidar {
namespace {

template <typename Functor, int N>
void expectSameAsAutodiff(const ceres::CostFunction& analytic, const Functor& functor, const std::array<double, 7>& b) {
  ceres::AutoDiffCostFunction<Functor, N, 7> autodiff(new Functor(functor));
  const double* params[] = {b.data()};
  double r_a[N], r_d[N], J_a[N * 7], J_d[N * 7];
  double* jac_a[] = {J_a};
  double* jac_d[] = {J_d};
  ASSERT_TRUE(analytic.Evaluate(params, r_a, jac_a));
  ASSERT_TRUE(autodiff.Evaluate(params, r_d, jac_d));
  for (int i = 0; i < N; ++i) EXPECT_NEAR(r_a[i], r_d[i], 1e-12) << "residual " << i;
  for (int k = 0; k < N * 7; ++k) EXPECT_NEAR(J_a[k], J_d[k], 1e-12) << "jacobian entry " << k;
  // Residuals alone (no Jacobian requested) are the same.
  double r_only[N];
  ASSERT_TRUE(analytic.Evaluate(params, r_only, nullptr));
  for (int i = 0; i < N; ++i) EXPECT_DOUBLE_EQ(r_only[i], r_a[i]);
}

std::array<double, 7> poseBlock(const SE3& pose) {
  std::array<double, 7> b{};
  poseToBlock(pose, b.data());
  return b;
}

TEST(LidarAnalyticCosts, JacobiansEqualAutodiff) {
  const SE3 pose = SE3::exp((Vector6d() << 0.3, -0.2, 0.1, 0.05, -0.1, 0.2).finished());
  std::array<double, 7> unit = poseBlock(pose);
  std::array<double, 7> off_sphere = unit;
  for (int k = 0; k < 4; ++k) off_sphere[k] *= 1.07;  // |q| = 1.07
  const Eigen::Vector3d p(1, 2, 3), a(0, 1, 0), b(1, 1, 1), n = Eigen::Vector3d(0.2, 0.3, 0.9).normalized();
  for (const auto& block : {unit, off_sphere, poseBlock(SE3())}) {
    expectSameAsAutodiff<PointToLineResidual, 3>(PointToLineCost(p, a, b), PointToLineResidual(p, a, b), block);
    expectSameAsAutodiff<PointToPlaneResidual, 1>(PointToPlaneCost(p, n, 0.5), PointToPlaneResidual(p, n, 0.5),
                                                  block);
  }
}

TEST(LidarAnalyticCosts, ResidualsMatchHandComputedDistances) {
  // Point (3, 4, 5) rotated 90 deg about x -> (3, -5, 4), plus t = (0, 0, 1) -> (3, -5, 5):
  // 4 above the plane z = 1; from the x axis (a = 0, b = (1, 0, 0)) it is
  // |(p - a) x (p - b)| / |a - b| = |(3, -5, 5) x (2, -5, 5)| = |(0, -5, -5)| = 5 sqrt 2 away.
  const SE3 pose(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX())), {0, 0, 1});
  const auto b = poseBlock(pose);
  const double* params[] = {b.data()};
  double r = 0;
  ASSERT_TRUE(PointToPlaneCost({3, 4, 5}, {0, 0, 1}, -1.0).Evaluate(params, &r, nullptr));
  EXPECT_NEAR(r, 4.0, 1e-12);
  double line[3];
  ASSERT_TRUE(PointToLineCost({3, 4, 5}, {0, 0, 0}, {1, 0, 0}).Evaluate(params, line, nullptr));
  EXPECT_NEAR(Eigen::Vector3d(line[0], line[1], line[2]).norm(), 5.0 * std::sqrt(2.0), 1e-12);
}

}  // namespace
}  // namespace riw::slam::lidar
