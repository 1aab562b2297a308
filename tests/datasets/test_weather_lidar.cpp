// LiDAR weather: two-way extinction, loss below the detection threshold (closed form with
// Lambert's W), near-range spurious echoes, determinism.
#include <gtest/gtest.h>

#include <riw/core/error.hpp>
#include <riw/datasets/weather/lidar_weather.hpp>

#include <cmath>
#include <limits>

namespace riw::weather {
namespace {

/// n points with ranges uniform in [r0, r1] (deterministic), all of reflectance rho, spread
/// over directions; label = class 40 with the point index as instance (to track order).
PointCloud rangeCloud(size_t n, double r0, double r1, float rho) {
  PointCloud c;
  for (size_t i = 0; i < n; ++i) {
    const double r = r0 + (r1 - r0) * (i + 0.5) / n;
    const double az = 0.001 * i, el = -0.1;
    c.xyz.emplace_back(Eigen::Vector3d(r * std::cos(el) * std::cos(az), r * std::cos(el) * std::sin(az),
                                       r * std::sin(el)).cast<float>());
    c.intensity.push_back(rho);
    c.label.push_back(makeLabel(40, static_cast<uint16_t>(i % 65536)));
  }
  return c;
}

/// Independent solution of rho * exp(-2 a R) / R^2 = min_rho / Rmax^2 by bisection.
double detectionRangeByBisection(double rho, double a, const LidarWeatherConfig& c) {
  const double target = c.min_reflectance / (c.max_range * c.max_range);
  double lo = 1e-3, hi = 1e4;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (rho * std::exp(-2 * a * mid) / (mid * mid) >= target ? lo : hi) = mid;
  }
  return lo;
}

TEST(WeatherLidar, DetectionRangeIsTheLambertWClosedForm) {
  LidarWeatherConfig c;
  for (double a : {0.005, 0.02, 0.06})
    for (double rho : {0.1, 0.3, 0.9}) {
      const double r = lidarDetectionRange(rho, a, c);
      EXPECT_NEAR(r, detectionRangeByBisection(rho, a, c), 1e-6 * r) << a << " " << rho;
      EXPECT_NEAR(lidarReturnPower(rho, r, a) / (c.min_reflectance / (c.max_range * c.max_range)), 1.0, 1e-9);
    }
  // Clear air: a min_reflectance target is seen exactly to max_range, brighter ones further.
  EXPECT_DOUBLE_EQ(lidarDetectionRange(0.1, 0.0, c), 120.0);
  EXPECT_DOUBLE_EQ(lidarDetectionRange(0.4, 0.0, c), 240.0);
  EXPECT_DOUBLE_EQ(lidarDetectionRange(0.01, 0.0, c), 120.0);  // floored reflectance
  // Hand check: alpha = 0.02, rho = 0.3: W(0.02 * 120 * sqrt(3)) = W(4.1569) = 1.2233 -> 61.16 m.
  EXPECT_NEAR(lidarDetectionRange(0.3, 0.02, c), 61.16, 0.01);
}

TEST(WeatherLidar, FogDropsTheClosedFormFractionAndAttenuates) {
  LidarWeatherConfig c;
  c.fog_spurious_prob = 0.0;
  const size_t n = 20000;
  const PointCloud scan = rangeCloud(n, 1.0, 100.0, 0.3f);
  LidarWeatherStats st;
  const PointCloud out = applyLidarWeather(scan, Weather::kFog, c, 1, &st);
  const double r_star = lidarDetectionRange(0.3, c.fog_alpha, c);
  const double expected_lost = (100.0 - r_star) / 99.0;  // uniform ranges on [1, 100]
  EXPECT_NEAR(static_cast<double>(st.lost) / n, expected_lost, 1.5 / n);
  EXPECT_EQ(st.output, out.size());
  EXPECT_EQ(st.input - st.lost, out.size());
  EXPECT_EQ(st.spurious, 0u);
  ASSERT_TRUE(out.hasLabels());
  uint16_t prev = 0;
  for (size_t i = 0; i < out.size(); ++i) {
    const double r = out.xyz[i].cast<double>().norm();
    EXPECT_LE(r, r_star + 1e-3);
    EXPECT_NEAR(out.intensity[i], 0.3 * std::exp(-2 * c.fog_alpha * r), 1e-5);
    if (i > 0) {
      EXPECT_GT(labelInstance(out.label[i]), prev);  // ring order kept
    }
    prev = labelInstance(out.label[i]);
  }
  // Rain: weaker extinction, fewer losses (none inside 100 m for this target).
  const PointCloud rain = applyLidarWeather(scan, Weather::kRain, LidarWeatherConfig{}, 1, &st);
  EXPECT_GT(rain.size(), out.size());
  // Clear and illumination variants do not touch the scan.
  for (Weather w : {Weather::kClear, Weather::kSunset, Weather::kOvercast}) {
    const PointCloud same = applyLidarWeather(scan, w, c, 1);
    ASSERT_EQ(same.size(), scan.size());
    EXPECT_EQ(same.intensity, scan.intensity);
  }
}

TEST(WeatherLidar, AddsNearRangeSpuriousReturns) {
  LidarWeatherConfig c;
  c.fog_spurious_prob = 0.1;
  const size_t n = 20000;
  const PointCloud scan = rangeCloud(n, 70.0, 80.0, 0.3f);  // all beyond the fog range
  LidarWeatherStats st;
  const PointCloud out = applyLidarWeather(scan, Weather::kFog, c, 9, &st);
  EXPECT_EQ(st.lost, n);  // every hard target is lost ...
  const double sigma = std::sqrt(n * 0.1 * 0.9);
  EXPECT_NEAR(static_cast<double>(st.spurious), n * 0.1, 4 * sigma);  // ... echoes replace 10%
  ASSERT_EQ(out.size(), st.spurious);
  double mean_range = 0;
  for (size_t i = 0; i < out.size(); ++i) {
    const double r = out.xyz[i].cast<double>().norm();
    EXPECT_GE(r, c.spurious_range_min - 1e-4);
    EXPECT_LE(r, c.spurious_range_max + 1e-4);
    EXPECT_EQ(out.label[i], 0u);  // unlabelled
    EXPECT_FLOAT_EQ(out.intensity[i], static_cast<float>(c.spurious_reflectance));
    mean_range += r / out.size();
  }
  EXPECT_NEAR(mean_range, 0.5 * (c.spurious_range_min + c.spurious_range_max), 0.1);
  // A strong near target wins against the weak fog echo (strongest return is reported).
  const PointCloud near = rangeCloud(n, 3.0, 3.0, 0.9f);
  LidarWeatherStats st_near;
  applyLidarWeather(near, Weather::kFog, c, 9, &st_near);
  EXPECT_EQ(st_near.lost, 0u);
  EXPECT_LT(st_near.spurious, n * 0.1 * 0.1);  // only echoes closer than ~1 m can win
}

TEST(WeatherLidar, SeededAndRejectsNonFinitePoints) {
  LidarWeatherConfig c;
  const PointCloud scan = rangeCloud(5000, 1.0, 90.0, 0.5f);
  const PointCloud a = applyLidarWeather(scan, Weather::kFog, c, 3);
  const PointCloud b = applyLidarWeather(scan, Weather::kFog, c, 3);
  const PointCloud d = applyLidarWeather(scan, Weather::kFog, c, 4);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.label, b.label);
  for (size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a.xyz[i], b.xyz[i]);
  EXPECT_NE(a.label, d.label);
  PointCloud bad = scan;
  bad.xyz[10].x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(applyLidarWeather(bad, Weather::kFog, c, 1), Error);
}

}  // namespace
}  // namespace riw::weather
