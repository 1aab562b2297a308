// Ground statistics on constructed clouds with a known answer: a tilted plane with Gaussian
// noise plus clutter (a wall, a pole, a box) gives the known ground share, the plane's noise
// as residual RMS (least squares in 64-point cells leaves sigma * sqrt(61 / 64)) and the
// plane's tilt; steep planes are not ground.
#include <riw/core/error.hpp>
#include <riw/slam/lidar/ground_statistics.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace riw::slam {
namespace {

constexpr double kSigma = 0.015;

double planeZ(double x, double y) { return -1.73 + 0.02 * x + 0.01 * y; }

/// Ground on a 0.25 m grid over |x|, |y| < 30 m (2 m cells hold 8 x 8 points), outside 3 m.
size_t addGround(PointCloud& c, std::mt19937& rng, double sigma) {
  std::normal_distribution<double> noise(0.0, sigma);
  size_t n = 0;
  for (int i = -120; i < 120; ++i)
    for (int j = -120; j < 120; ++j) {
      const double x = 0.25 * i + 0.125, y = 0.25 * j + 0.125;
      if (x * x + y * y < 9.0) continue;
      c.push(Eigen::Vector3f(static_cast<float>(x), static_cast<float>(y), static_cast<float>(planeZ(x, y) + noise(rng))), 0.3f);
      ++n;
    }
  return n;
}

/// Non-ground: a wall (x = 15, 0.5..3 m above the plane), a pole and a 1.5 m box top.
size_t addClutter(PointCloud& c) {
  size_t n = 0;
  auto add = [&](double x, double y, double h) {
    c.push(Eigen::Vector3f(static_cast<float>(x), static_cast<float>(y), static_cast<float>(planeZ(x, y) + h)), 0.5f);
    ++n;
  };
  for (double y = -10; y <= 10; y += 0.1)
    for (double h = 0.5; h <= 3.0; h += 0.1) add(15.0, y, h);
  for (double h = 0.4; h <= 6.0; h += 0.05) add(-8.0, 4.0, h);
  for (double x = 5; x <= 7; x += 0.1)
    for (double y = 3; y <= 4.5; y += 0.1) add(x, y, 1.5);
  return n;
}

TEST(GroundStatistics, TiltedNoisyPlaneGivesKnownShareResidualAndTilt) {
  std::mt19937 rng(5);
  PointCloud c;
  const size_t ground = addGround(c, rng, kSigma);
  const size_t clutter = addClutter(c);
  const GroundStats st = groundStatistics(c);
  EXPECT_EQ(st.points, ground + clutter);
  // Ground points beyond 4 sigma of the plane leave the 8 cm band: 6e-5 of them.
  EXPECT_NEAR(st.ground_share, static_cast<double>(ground) / (ground + clutter), 1e-3);
  EXPECT_LE(st.ground_points, ground);
  EXPECT_NEAR(st.residual_rms_m, kSigma * std::sqrt(61.0 / 64.0), 0.0005);
  EXPECT_NEAR(st.cell_rms_median_m, kSigma * std::sqrt(61.0 / 64.0), 0.001);
  EXPECT_NEAR(st.tilt_median_deg, std::atan(std::hypot(0.02, 0.01)) * 180.0 / M_PI, 0.1);
  EXPECT_GT(st.cells, 800u);
}

TEST(GroundStatistics, NoiseFreePlaneHasZeroResidualAndPoolingKeepsTotals) {
  std::mt19937 rng(1);
  PointCloud flat, noisy;
  addGround(flat, rng, 0.0);
  addGround(noisy, rng, 0.03);
  const GroundStats a = groundStatistics(flat), b = groundStatistics(noisy);
  EXPECT_NEAR(a.ground_share, 1.0, 1e-12);
  EXPECT_LT(a.residual_rms_m, 1e-5);
  EXPECT_NEAR(b.residual_rms_m, 0.03 * std::sqrt(61.0 / 64.0), 0.002);
  const GroundStats both = combineGroundStatistics({a, b});
  EXPECT_EQ(both.points, a.points + b.points);
  EXPECT_EQ(both.ground_points, a.ground_points + b.ground_points);
  EXPECT_NEAR(both.residual_rms_m,
              std::sqrt((a.residual_sum_sq + b.residual_sum_sq) / static_cast<double>(a.ground_points + b.ground_points)), 1e-12);
}

TEST(GroundStatistics, SteepPlanesAreNotGround) {
  // A 30 deg ramp (an embankment or a car's windscreen) fits planes well but is not ground;
  // with max_tilt_deg raised above 30 it is.
  PointCloud c;
  for (int i = 0; i < 120; ++i)
    for (int j = 0; j < 120; ++j) {
      const double x = 3.05 + 0.1 * i, y = -5.95 + 0.1 * j;  // 2 m cells of 20 x 20 points
      c.push(Eigen::Vector3f(float(x), float(y), float(-1.73 + std::tan(M_PI / 6) * (x - 3.0))), 0.3f);
    }
  GroundStatsConfig cfg;
  EXPECT_EQ(groundStatistics(c, cfg).ground_points, 0u);
  cfg.max_tilt_deg = 31.0;
  cfg.candidates.height_threshold = 10.0;  // every point a candidate: only the tilt test decides
  cfg.candidates.max_ground_z = 100.0;
  std::vector<uint8_t> flags;
  const GroundStats st = groundStatistics(c, cfg, &flags);
  EXPECT_NEAR(st.ground_share, 1.0, 1e-9);
  EXPECT_EQ(std::count(flags.begin(), flags.end(), kGround), static_cast<std::ptrdiff_t>(c.size()));
  EXPECT_NEAR(st.tilt_median_deg, 30.0, 0.01);
}

TEST(GroundStatistics, RejectsBadConfig) {
  PointCloud c;
  GroundStatsConfig cfg;
  cfg.cell_size = 0;
  EXPECT_THROW(groundStatistics(c, cfg), Error);
  cfg = GroundStatsConfig();
  const GroundStats empty = groundStatistics(c, cfg);
  EXPECT_EQ(empty.points, 0u);
  EXPECT_EQ(empty.ground_share, 0.0);
}

}  // namespace
}  // namespace riw::slam
