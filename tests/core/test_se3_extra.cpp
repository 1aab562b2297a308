// More SO(3)/SE(3) cases: right Jacobian, rotation angle near 0 and pi, KITTI re-orthonormalisation.
#include <riw/core/se3.hpp>

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <random>

namespace riw {
namespace {

TEST(SE3Extra, RightJacobianMatchesNumericDerivative) {
  // exp(phi + d) ~= exp(phi) exp(J_r(phi) d) for small d (Barfoot Eq. 7.77 with J_r(phi) = J_l(-phi)).
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 0.8);
  for (int k = 0; k < 20; ++k) {
    const Eigen::Vector3d phi(n(rng), n(rng), n(rng));
    Eigen::Matrix3d numeric;
    const double h = 1e-6;
    for (int i = 0; i < 3; ++i) {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      d[i] = h;
      const Eigen::Vector3d plus = so3Log(so3Exp(phi).transpose() * so3Exp(phi + d));
      const Eigen::Vector3d minus = so3Log(so3Exp(phi).transpose() * so3Exp(phi - d));
      numeric.col(i) = (plus - minus) / (2 * h);
    }
    EXPECT_LT((numeric - so3RightJacobian(phi)).norm(), 1e-7);
  }
}

TEST(SE3Extra, RotationAngleIsExactFromZeroToPi) {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.2, -0.7, 0.4).normalized();
  for (double theta : {0.0, 1e-9, 1e-4, 0.5, 2.0, M_PI - 1e-6, M_PI}) {
    EXPECT_NEAR(rotationAngle(so3Exp(theta * axis)), theta, 1e-9) << theta;
  }
}

TEST(SE3Extra, FromKittiReorthonormalisesPrintedRotations) {
  // %e keeps 7 significant digits, so a printed rotation is orthonormal only to ~1e-7.
  const SE3 T(so3Exp(Eigen::Vector3d(0.1, -0.3, 1.2)), Eigen::Vector3d(12.5, -0.3, 300.25));
  std::array<double, 12> v = T.toKitti();
  for (double& x : v) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%e", x);
    x = std::strtod(buf, nullptr);
  }
  const SE3 back = SE3::fromKitti(v);
  const Eigen::Matrix3d R = back.rotation();
  EXPECT_LT((R * R.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  EXPECT_LT((R - T.rotation()).norm(), 2e-6);
  EXPECT_LT((back.translation() - T.translation()).norm(), 1e-3);  // 300.25 -> 3.002500e+02
}

TEST(SE3Extra, ExpLogRoundTripWithLargeTranslation) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 50; ++k) {
    Vector6d xi;
    xi << 500 * u(rng), 500 * u(rng), 50 * u(rng), 2 * u(rng), 2 * u(rng), 2 * u(rng);
    if (xi.tail<3>().norm() > M_PI - 1e-3) continue;
    EXPECT_LT((SE3::exp(xi).log() - xi).norm(), 1e-8 * xi.norm());
  }
}

}  // namespace
}  // namespace riw
