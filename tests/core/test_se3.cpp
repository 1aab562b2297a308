#include <riw/core/se3.hpp>

#include <gtest/gtest.h>

#include <random>

namespace riw {
namespace {

Vector6d randomTwist(std::mt19937& rng, double scale) {
  std::normal_distribution<double> n(0.0, scale);
  Vector6d xi;
  for (int i = 0; i < 6; ++i) xi[i] = n(rng);
  return xi;
}

TEST(SE3, ExpLogRoundTrip) {
  std::mt19937 rng(1);
  for (int k = 0; k < 200; ++k) {
    const Vector6d xi = randomTwist(rng, 0.8);
    if (xi.tail<3>().norm() >= M_PI - 1e-3) continue;
    EXPECT_LT((SE3::exp(xi).log() - xi).norm(), 1e-9);
  }
}

TEST(SE3, SO3ExpOfKnownRotation) {
  const Eigen::Matrix3d R = so3Exp(Eigen::Vector3d(0, 0, M_PI / 2));
  EXPECT_NEAR(R(0, 0), 0.0, 1e-12);
  EXPECT_NEAR(R(1, 0), 1.0, 1e-12);
  EXPECT_NEAR(R(0, 1), -1.0, 1e-12);
  EXPECT_NEAR(so3Log(R).z(), M_PI / 2, 1e-12);
}

TEST(SE3, LogNearPi) {
  const Eigen::Vector3d phi = Eigen::Vector3d(1, 2, 3).normalized() * (M_PI - 1e-7);
  EXPECT_LT((so3Log(so3Exp(phi)) - phi).norm(), 1e-6);
}

TEST(SE3, InverseAndComposition) {
  std::mt19937 rng(2);
  const SE3 a = SE3::exp(randomTwist(rng, 1.0)), b = SE3::exp(randomTwist(rng, 1.0));
  EXPECT_LT(((a * a.inverse()).matrix() - Eigen::Matrix4d::Identity()).norm(), 1e-12);
  EXPECT_LT(((a * b).matrix() - a.matrix() * b.matrix()).norm(), 1e-12);
  const Eigen::Vector3d p(1, -2, 3);
  EXPECT_LT(((a * b) * p - a * (b * p)).norm(), 1e-12);
}

TEST(SE3, KittiRoundTrip) {
  std::mt19937 rng(3);
  const SE3 a = SE3::exp(randomTwist(rng, 1.0));
  const SE3 b = SE3::fromKitti(a.toKitti());
  EXPECT_LT((a.matrix() - b.matrix()).norm(), 1e-12);
  const auto v = a.toKitti();
  EXPECT_DOUBLE_EQ(v[3], a.translation().x());
  EXPECT_DOUBLE_EQ(v[1], a.rotation()(0, 1));
}

TEST(SE3, InterpolationEndpointsAndMidpoint) {
  const SE3 a;
  const SE3 b(so3Exp(Eigen::Vector3d(0, 0, 1.0)), Eigen::Vector3d(2, 0, 0));
  EXPECT_LT((interpolate(a, b, 0.0).matrix() - a.matrix()).norm(), 1e-12);
  EXPECT_LT((interpolate(a, b, 1.0).matrix() - b.matrix()).norm(), 1e-12);
  const SE3 mid = interpolate(a, b, 0.5);
  EXPECT_NEAR(so3Log(mid.rotation()).z(), 0.5, 1e-12);
  // Midpoint of the screw motion composed with itself gives b.
  EXPECT_LT(((mid * mid).matrix() - b.matrix()).norm(), 1e-12);
}

TEST(SE3, LeftJacobianMatchesNumericDerivative) {
  // exp(phi + d) ~= exp(J_l(phi) d) exp(phi) for small d (Barfoot Eq. 7.76).
  std::mt19937 rng(4);
  for (int k = 0; k < 20; ++k) {
    const Eigen::Vector3d phi = randomTwist(rng, 0.7).head<3>();
    const Eigen::Matrix3d Jl = so3LeftJacobian(phi);
    Eigen::Matrix3d numeric;
    const double h = 1e-6;
    for (int i = 0; i < 3; ++i) {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      d[i] = h;
      const Eigen::Vector3d plus = so3Log(so3Exp(phi + d) * so3Exp(phi).transpose());
      const Eigen::Vector3d minus = so3Log(so3Exp(phi - d) * so3Exp(phi).transpose());
      numeric.col(i) = (plus - minus) / (2 * h);
    }
    EXPECT_LT((numeric - Jl).norm(), 1e-7);
    EXPECT_LT((so3LeftJacobianInverse(phi) * Jl - Eigen::Matrix3d::Identity()).norm(), 1e-9);
  }
}

TEST(SE3, AdjointMatchesConjugation) {
  std::mt19937 rng(5);
  const SE3 T = SE3::exp(randomTwist(rng, 1.0));
  const Vector6d xi = randomTwist(rng, 0.3);
  const SE3 lhs = T * SE3::exp(xi) * T.inverse();
  const SE3 rhs = SE3::exp(T.adjoint() * xi);
  EXPECT_LT((lhs.matrix() - rhs.matrix()).norm(), 1e-10);
}

TEST(SE3, PoseParametersRoundTrip) {
  std::mt19937 rng(6);
  const SE3 T = SE3::exp(randomTwist(rng, 1.0));
  const PoseParameters p(T);
  EXPECT_LT((p.toSE3().matrix() - T.matrix()).norm(), 1e-12);
  const Eigen::Vector3d x(0.3, 1.0, -4.0);
  EXPECT_LT((transformPoint<double>(p.q, p.t, x) - T * x).norm(), 1e-12);
}

}  // namespace
}  // namespace riw
