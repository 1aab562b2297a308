// Fog: Koschmieder's law I = J*t + A*(1-t), t = exp(-beta*d), checked against the closed form.
#include <gtest/gtest.h>

#include <riw/core/error.hpp>
#include <riw/datasets/weather/camera_weather.hpp>

#include <cmath>
#include <limits>

namespace riw::weather {
namespace {

WeatherInput constantInput(cv::Vec3f colour, float distance, cv::Size size = {64, 48}) {
  WeatherInput in;
  in.linear_rgb = cv::Mat(size, CV_32FC3, cv::Scalar(colour[0], colour[1], colour[2]));
  in.range = cv::Mat(size, CV_32F, cv::Scalar(distance));
  return in;
}

TEST(WeatherFog, ConstantImageEqualsClosedForm) {
  const cv::Vec3f J(0.3f, 0.5f, 0.7f);
  FogConfig cfg;
  cfg.beta = 0.02;
  cfg.airlight = {0.8, 0.82, 0.85};
  const float d = 40.f;
  const cv::Mat out = applyFog(constantInput(J, d), cfg);
  ASSERT_EQ(out.type(), CV_32FC3);
  const double t = std::exp(-0.02 * 40.0);  // 0.449329
  for (int y = 0; y < out.rows; ++y)
    for (int x = 0; x < out.cols; ++x)
      for (int c = 0; c < 3; ++c)
        ASSERT_EQ(out.at<cv::Vec3f>(y, x)[c], static_cast<float>(J[c] * t + cfg.airlight[c] * (1.0 - t)));
  // Hand-computed value of the red channel: 0.3*0.449329 + 0.8*0.550671 = 0.575336.
  EXPECT_NEAR(out.at<cv::Vec3f>(0, 0)[0], 0.575336, 1e-6);
}

TEST(WeatherFog, ZeroDistanceUnchangedAndFarIsAirlight) {
  const cv::Vec3f J(0.1f, 0.4f, 0.9f);
  FogConfig cfg;
  const cv::Mat near = applyFog(constantInput(J, 0.f), cfg);
  EXPECT_EQ(cv::norm(near, constantInput(J, 0.f).linear_rgb, cv::NORM_INF), 0.0);
  for (float far : {1e4f, std::numeric_limits<float>::infinity(), std::numeric_limits<float>::quiet_NaN()}) {
    const cv::Mat out = applyFog(constantInput(J, far), cfg);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(out.at<cv::Vec3f>(5, 7)[c], static_cast<float>(cfg.airlight[c])) << far;
  }
}

TEST(WeatherFog, TransmissionMonotonicInDistance) {
  EXPECT_EQ(fogTransmission(0.0, 0.02), 1.0);
  EXPECT_EQ(fogTransmission(-3.0, 0.02), 1.0);
  EXPECT_EQ(fogTransmission(std::numeric_limits<double>::infinity(), 0.02), 0.0);
  // Visibility (contrast threshold 5%): ln(20)/beta = 149.8 m.
  EXPECT_NEAR(fogTransmission(std::log(20.0) / 0.02, 0.02), 0.05, 1e-12);
  double prev = 1.0;
  for (double d = 0.5; d < 600.0; d += 0.5) {
    const double t = fogTransmission(d, 0.02);
    EXPECT_LT(t, prev) << d;
    prev = t;
  }
  // On an image: a distance ramp moves each pixel monotonically towards the airlight.
  WeatherInput in = constantInput({0.1f, 0.1f, 0.1f}, 0.f, {200, 1});
  for (int x = 0; x < 200; ++x) in.range.at<float>(0, x) = 2.0f * x;
  FogConfig cfg;
  const cv::Mat out = applyFog(in, cfg);
  for (int x = 1; x < 200; ++x)
    EXPECT_LT(std::abs(out.at<cv::Vec3f>(0, x)[0] - cfg.airlight[0]),
              std::abs(out.at<cv::Vec3f>(0, x - 1)[0] - cfg.airlight[0]));
}

TEST(WeatherFog, RejectsMissingOrMismatchedDepth) {
  WeatherInput in = constantInput({0.5f, 0.5f, 0.5f}, 10.f);
  in.range = cv::Mat();
  EXPECT_THROW(applyFog(in, FogConfig{}), Error);
  in.range = cv::Mat(10, 10, CV_32F, cv::Scalar(1));
  EXPECT_THROW(applyFog(in, FogConfig{}), Error);
  in.linear_rgb = cv::Mat(48, 64, CV_8UC3);
  EXPECT_THROW(applyFog(in, FogConfig{}), Error);
}

}  // namespace
}  // namespace riw::weather
