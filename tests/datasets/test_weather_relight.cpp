// relightApproximate: the renderer's Lambertian shading inverted and re-applied (closed forms).
#include <gtest/gtest.h>

#include <riw/core/error.hpp>
#include <riw/datasets/weather/camera_weather.hpp>

#include <cmath>
#include <limits>

namespace riw::weather {
namespace {

/// Flat ground (normal up) in the lower half, sky in the upper half.
WeatherInput groundAndSky(cv::Size size = {64, 40}) {
  WeatherInput in;
  in.camera.fx = in.camera.fy = 50;
  in.camera.cx = size.width / 2.0;
  in.camera.cy = size.height / 2.0;
  Eigen::Matrix3d R;
  R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  in.T_world_cam = SE3(R, Eigen::Vector3d(0, 0, 1.65));
  in.linear_rgb = cv::Mat(size, CV_32FC3, cv::Scalar(0.2, 0.3, 0.4));
  in.range = cv::Mat(size, CV_32F, cv::Scalar(std::numeric_limits<float>::infinity()));
  in.range.rowRange(size.height / 2, size.height).setTo(cv::Scalar(10));
  in.normal = cv::Mat(size, CV_32FC3, cv::Scalar(0, 0, 1));
  in.sun_visible = cv::Mat(size, CV_8U, cv::Scalar(255));
  return in;
}

TEST(WeatherRelight, SameLightKeepsSurfacesAndDrawsTheSky) {
  const WeatherInput in = groundAndSky();
  const LightingPreset day;
  const cv::Mat out = relightApproximate(in, day, day);
  for (int y = 20; y < 40; ++y)
    for (int x = 0; x < 64; ++x)
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(out.at<cv::Vec3f>(y, x)[k], in.linear_rgb.at<cv::Vec3f>(y, x)[k], 1e-6);
  // Sky: horizon + (zenith - horizon) * sqrt(d_z), d_z of the pixel's ray (column cx).
  for (int y : {0, 10, 19}) {
    const double t = (20.0 - y) / 50.0, up = std::sqrt(t / std::sqrt(1.0 + t * t));
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(out.at<cv::Vec3f>(y, 32)[k], day.sky_horizon[k] + (day.sky_zenith[k] - day.sky_horizon[k]) * up, 1e-5);
  }
}

TEST(WeatherRelight, GroundScalesByTheIrradianceRatio) {
  WeatherInput in = groundAndSky();
  const LightingPreset day;  // sun at 50 deg: E_R = 0.30 * 1.0 + 1.0 * sin(50 deg) = 1.0660
  const LightingPreset overcast = OvercastConfig::lightDefaults();  // E_R = 0.62
  const cv::Mat out = relightApproximate(in, day, overcast);
  EXPECT_NEAR(out.at<cv::Vec3f>(30, 10)[0], 0.2 * 0.62 / (0.30 + std::sin(50 * M_PI / 180)), 1e-6);
  EXPECT_NEAR(0.62 / (0.30 + std::sin(50 * M_PI / 180)), 0.5816, 1e-4);  // hand-computed
  // A pixel in the clear render's shadow had only ambient light; under a new sun it is lit.
  in.sun_visible.at<uint8_t>(30, 10) = 0;
  const LightingPreset sunset = IlluminationConfig::sunsetDefaults().light;
  const cv::Mat relit = relightApproximate(in, day, sunset);
  const double e_shadow = 0.30 * 1.0, e_sunset = 0.20 + 1.30 * std::sin(5 * M_PI / 180);
  EXPECT_NEAR(relit.at<cv::Vec3f>(30, 10)[0], 0.2 * e_sunset / e_shadow, 1e-6);
}

TEST(WeatherRelight, NeedsGeometry) {
  WeatherInput in = groundAndSky();
  in.normal = cv::Mat();
  EXPECT_THROW(relightApproximate(in, LightingPreset{}, LightingPreset{}), Error);
}

}  // namespace
}  // namespace riw::weather
