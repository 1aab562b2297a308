// Ceres cost functors of the scan-to-map registration against hand-computed values, their
// autodiff Jacobians against finite differences, line/plane fits and the k-d tree.
#include <riw/slam/lidar/cost_functors.hpp>
#include <riw/slam/lidar/kd_tree.hpp>
#include <riw/slam/lidar/registration.hpp>

#include <ceres/autodiff_cost_function.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace riw::slam::lidar {
namespace {

std::array<double, 7> block(const SE3& pose) {
  std::array<double, 7> b{};
  poseToBlock(pose, b.data());
  return b;
}

TEST(LidarResiduals, PointToLineMatchesHandComputedDistance) {
  // Line along x through the origin; point (0, 1, 0) moved by t = (0, 0, 2) -> (0, 1, 2).
  // (p - a) x (p - b) / |a - b| with a = 0, b = (1, 0, 0): (0, 1, 2) x (-1, 1, 2) = (0, -2, 1).
  const PointToLineResidual f({0, 1, 0}, {0, 0, 0}, {1, 0, 0});
  const auto b = block(SE3(Eigen::Quaterniond::Identity(), {0, 0, 2}));
  double r[3];
  ASSERT_TRUE(f(b.data(), r));
  EXPECT_NEAR(r[0], 0.0, 1e-12);
  EXPECT_NEAR(r[1], -2.0, 1e-12);
  EXPECT_NEAR(r[2], 1.0, 1e-12);
  EXPECT_NEAR(Eigen::Vector3d(r[0], r[1], r[2]).norm(), std::sqrt(5.0), 1e-12);
  // The distance does not depend on where a and b sit on the line or on |a - b|.
  const PointToLineResidual g({0, 1, 0}, {-3, 0, 0}, {7, 0, 0});
  double s[3];
  g(b.data(), s);
  EXPECT_NEAR(Eigen::Vector3d(s[0], s[1], s[2]).norm(), std::sqrt(5.0), 1e-12);
}

TEST(LidarResiduals, PointToPlaneMatchesHandComputedDistance) {
  // Plane z = 1 (n = (0, 0, 1), d = -1). Point (3, 4, 5) rotated 90 deg about x -> (3, -5, 4),
  // plus t = (0, 0, 1) -> (3, -5, 5): signed distance 4.
  const PointToPlaneResidual f({3, 4, 5}, {0, 0, 1}, -1.0);
  const SE3 pose(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX())), {0, 0, 1});
  const auto b = block(pose);
  double r = 0;
  ASSERT_TRUE(f(b.data(), &r));
  EXPECT_NEAR(r, 4.0, 1e-12);
  // A tilted plane x + y = 2 (n = (1, 1, 0) / sqrt 2, d = -sqrt 2) and the identity pose:
  // point (2, 2, 7) -> (2 + 2 - 2) / sqrt 2 = sqrt 2.
  const PointToPlaneResidual g({2, 2, 7}, Eigen::Vector3d(1, 1, 0).normalized(), -std::sqrt(2.0));
  const auto id = block(SE3());
  g(id.data(), &r);
  EXPECT_NEAR(r, std::sqrt(2.0), 1e-12);
}

template <typename Functor, int N>
void expectJacobianMatchesFiniteDifferences(const Functor& functor, const SE3& pose) {
  ceres::AutoDiffCostFunction<Functor, N, 7> cost(new Functor(functor));
  auto b = block(pose);
  const double* params[] = {b.data()};
  double r[N], J[N * 7];
  double* jacobians[] = {J};
  ASSERT_TRUE(cost.Evaluate(params, r, jacobians));
  for (int k = 0; k < 7; ++k) {
    auto plus = b, minus = b;
    plus[k] += 1e-6, minus[k] -= 1e-6;
    double rp[N], rm[N];
    functor(plus.data(), rp);
    functor(minus.data(), rm);
    for (int i = 0; i < N; ++i) EXPECT_NEAR(J[i * 7 + k], (rp[i] - rm[i]) / 2e-6, 1e-5) << "residual " << i << " param " << k;
  }
}

TEST(LidarResiduals, AutodiffJacobiansMatchFiniteDifferences) {
  const SE3 pose = SE3::exp((Vector6d() << 0.3, -0.2, 0.1, 0.05, -0.1, 0.2).finished());
  expectJacobianMatchesFiniteDifferences<PointToLineResidual, 3>(PointToLineResidual({1, 2, 3}, {0, 1, 0}, {1, 1, 1}),
                                                                 pose);
  expectJacobianMatchesFiniteDifferences<PointToPlaneResidual, 1>(
      PointToPlaneResidual({1, 2, 3}, Eigen::Vector3d(0.2, 0.3, 0.9).normalized(), 0.5), pose);
}

TEST(LidarResiduals, LineAndPlaneFits) {
  // Five points on the line x = 1 + s, y = 2, z = 3 - s.
  std::vector<Eigen::Vector3d> line;
  for (int s = 0; s < 5; ++s) line.emplace_back(1.0 + 0.2 * s, 2.0, 3.0 - 0.2 * s);
  const LineFit lf = fitLine(line, 3.0);
  ASSERT_TRUE(lf.ok);
  const Eigen::Vector3d dir = (lf.a - lf.b).normalized();
  EXPECT_NEAR(std::abs(dir.dot(Eigen::Vector3d(1, 0, -1).normalized())), 1.0, 1e-9);
  EXPECT_NEAR((lf.a + lf.b).x() / 2, 1.4, 1e-9);  // centroid
  // Points on a plane are not a line.
  std::vector<Eigen::Vector3d> plane = {{0, 0, 2}, {1, 0, 2}, {0, 1, 2}, {1, 1, 2}, {0.5, 0.5, 2}};
  EXPECT_FALSE(fitLine(plane, 3.0).ok);
  const PlaneFit pf = fitPlane(plane, 0.2);
  ASSERT_TRUE(pf.ok);
  EXPECT_NEAR(std::abs(pf.normal.z()), 1.0, 1e-9);
  EXPECT_NEAR(pf.normal.dot(Eigen::Vector3d(7, -3, 2)) + pf.offset, 0.0, 1e-9);  // z = 2 lies on it
  // A point 0.5 m off the plane breaks the 0.2 m deviation test.
  plane.back().z() = 2.5;
  EXPECT_FALSE(fitPlane(plane, 0.2).ok);
  // Collinear points define no plane.
  EXPECT_FALSE(fitPlane(line, 0.2).ok);
}

TEST(LidarKdTree, KnnMatchesBruteForce) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-20.f, 20.f);
  std::vector<Eigen::Vector3f> pts(5000);
  for (auto& p : pts) p = {u(rng), u(rng), u(rng) * 0.1f};
  const KdTree tree(pts);
  for (int q = 0; q < 200; ++q) {
    const Eigen::Vector3f query(u(rng), u(rng), u(rng) * 0.1f);
    std::vector<std::pair<float, uint32_t>> brute;
    for (uint32_t i = 0; i < pts.size(); ++i) brute.emplace_back((pts[i] - query).squaredNorm(), i);
    std::sort(brute.begin(), brute.end());
    uint32_t idx[5];
    float d[5];
    ASSERT_EQ(tree.knn(query, 5, idx, d), 5);
    for (int j = 0; j < 5; ++j) {
      EXPECT_EQ(idx[j], brute[j].second);
      EXPECT_FLOAT_EQ(d[j], brute[j].first);
    }
    // With a radius: only the neighbours inside it.
    const float radius_sq = brute[2].first + 1e-6f;
    EXPECT_EQ(tree.knn(query, 5, idx, d, radius_sq), 3);
  }
  EXPECT_EQ(KdTree().knn({0, 0, 0}, 5, nullptr, nullptr), 0);
}

}  // namespace
}  // namespace riw::slam::lidar
