// Rain: only the appearance changes; seeded streaks, darkening, wet road with Fresnel.
#include <gtest/gtest.h>

#include <riw/core/error.hpp>
#include <riw/datasets/weather/camera_weather.hpp>

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <limits>

namespace riw::weather {
namespace {

/// A KITTI-like view: camera 1.65 m above a flat road looking along world +x; the lower half
/// is road (range from the ground-plane intersection), the upper half sky. Textured image.
WeatherInput roadScene(cv::Size size = {320, 120}) {
  WeatherInput in;
  in.camera.fx = in.camera.fy = 0.58 * size.width;
  in.camera.cx = size.width / 2.0;
  in.camera.cy = size.height / 2.0;
  in.camera.width = size.width;
  in.camera.height = size.height;
  Eigen::Matrix3d R;  // columns: camera x (right) = -y_w, camera y (down) = -z_w, camera z = +x_w
  R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  in.T_world_cam = SE3(R, Eigen::Vector3d(0, 0, 1.65));
  in.linear_rgb = cv::Mat(size, CV_32FC3);
  cv::RNG rng(7);
  rng.fill(in.linear_rgb, cv::RNG::UNIFORM, cv::Scalar::all(0.05), cv::Scalar::all(0.6));
  in.range = cv::Mat(size, CV_32F, cv::Scalar(std::numeric_limits<float>::infinity()));
  in.road_mask = cv::Mat::zeros(size, CV_8U);
  in.normal = cv::Mat(size, CV_32FC3, cv::Scalar(0, 0, 1));
  for (int y = 0; y < size.height; ++y) {
    const double dir_down = (y - in.camera.cy) / in.camera.fy;  // ray (x, y, 1) in the camera
    if (dir_down <= 0.02) continue;
    for (int x = 0; x < size.width; ++x) {
      const Eigen::Vector3d ray((x - in.camera.cx) / in.camera.fx, dir_down, 1.0);
      in.range.at<float>(y, x) = static_cast<float>(1.65 / dir_down * ray.norm());
      in.road_mask.at<uint8_t>(y, x) = 255;
    }
  }
  return in;
}

double meanLuminance(const cv::Mat& rgb) {
  const cv::Scalar m = cv::mean(rgb);
  return 0.2126 * m[0] + 0.7152 * m[1] + 0.0722 * m[2];
}

TEST(WeatherRain, ChangesOnlyAppearanceDeterministically) {
  const WeatherInput in = roadScene();
  const cv::Mat a = applyRain(in, RainConfig{}, 42);
  const cv::Mat b = applyRain(in, RainConfig{}, 42);
  const cv::Mat c = applyRain(in, RainConfig{}, 43);
  EXPECT_EQ(a.size(), in.linear_rgb.size());
  EXPECT_EQ(a.type(), CV_32FC3);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);  // same seed, same pixels
  EXPECT_GT(cv::norm(a, c, cv::NORM_INF), 0.05);  // other seed, other streaks
  EXPECT_LT(meanLuminance(a), 0.95 * meanLuminance(in.linear_rgb));
  // The input buffers are untouched.
  EXPECT_EQ(cv::norm(in.linear_rgb, roadScene().linear_rgb, cv::NORM_INF), 0.0);
}

TEST(WeatherRain, StreakPixelsExistAndAreSlantedBrightLines) {
  WeatherInput in = roadScene({400, 200});
  in.linear_rgb.setTo(cv::Scalar::all(0.05));  // dark scene: streaks brighten it
  RainConfig cfg;
  cfg.streak_angle_jitter_deg = 0.0;
  RainLayers layers;
  const cv::Mat out = applyRain(in, cfg, 1, &layers);
  ASSERT_EQ(layers.streak_alpha.size(), out.size());
  const int streak_px = cv::countNonZero(layers.streak_alpha > 0.05);
  EXPECT_GT(streak_px, 0.01 * out.total());
  EXPECT_LT(streak_px, 0.5 * out.total());
  cfg.streak_density = 0;
  RainLayers none;
  const cv::Mat dry = applyRain(in, cfg, 1, &none);
  EXPECT_EQ(cv::countNonZero(none.streak_alpha > 0), 0);
  const cv::Mat strong = layers.streak_alpha > 0.2;
  EXPECT_GT(cv::mean(out, strong)[1], cv::mean(dry, strong)[1] + 0.05);
  // Slant: the streak layer correlates best with itself shifted along the 12 deg direction.
  cv::Mat s;
  layers.streak_alpha.convertTo(s, CV_32F);
  const auto shifted = [&](int dx, int dy) {
    double sum = 0;
    for (int y = 20; y < s.rows - 20; ++y)
      for (int x = 20; x < s.cols - 20; ++x) sum += s.at<float>(y, x) * s.at<float>(y + dy, x + dx);
    return sum;
  };
  EXPECT_GT(shifted(2, 10), shifted(-2, 10));  // tan(12 deg) * 10 px ~ 2 px to the right
}

TEST(WeatherRain, NearSurfacesHideDistantStreaks) {
  WeatherInput in = roadScene();
  RainLayers open_sky, wall;
  applyRain(in, RainConfig{}, 5, &open_sky);
  in.range.setTo(cv::Scalar(1.0));  // a surface 1 m away: only the nearest drop layer shows
  in.road_mask.setTo(cv::Scalar(0));
  applyRain(in, RainConfig{}, 5, &wall);
  const double a = cv::sum(open_sky.streak_alpha)[0], b = cv::sum(wall.streak_alpha)[0];
  EXPECT_GT(b, 0.0);
  EXPECT_LT(b, 0.6 * a);
}

TEST(WeatherRain, WetRoadIsDarkerAndReflectsMoreAtGrazingAngles) {
  WeatherInput in = roadScene({320, 200});
  in.linear_rgb.setTo(cv::Scalar::all(0.4));
  RainConfig cfg;
  cfg.darken = 1.0;
  cfg.blur_sigma = 0.0;
  cfg.streak_density = 0.0;
  cfg.wet_specular = 0.0;
  RainLayers layers;
  const cv::Mat diffuse = applyRain(in, cfg, 3, &layers);
  // Without the specular term a road pixel is exactly L * (1 + w * (wet_albedo - 1)).
  for (int y = 0; y < diffuse.rows; ++y) {
    for (int x = 0; x < diffuse.cols; ++x) {
      const float w = layers.wetness.at<float>(y, x);
      const float v = diffuse.at<cv::Vec3f>(y, x)[0];
      if (in.road_mask.at<uint8_t>(y, x)) {
        ASSERT_GE(w, 0.5f);
        ASSERT_LE(w, 1.0f);
        ASSERT_NEAR(v, 0.4 * (1.0 + w * (cfg.wet_albedo - 1.0)), 1e-6);
      } else {
        ASSERT_EQ(w, 0.0f);
        ASSERT_FLOAT_EQ(v, 0.4f);
      }
    }
  }
  // Puddles exist, and not everywhere.
  const double puddles = cv::countNonZero(layers.wetness > 0.95) / double(cv::countNonZero(in.road_mask));
  EXPECT_GT(puddles, 0.05);
  EXPECT_LT(puddles, 0.8);
  // The specular term is Schlick's Fresnel for water (F0 = 0.02) times the reflected sky, per
  // unit squared wetness; it grows towards the horizon (grazing view).
  cfg.wet_specular = 1.0;
  const cv::Mat wet = applyRain(in, cfg, 3);
  const auto expectedFresnel = [&](int y, int x) {
    const Eigen::Vector3d ray((x - in.camera.cx) / in.camera.fx, (y - in.camera.cy) / in.camera.fy, 1.0);
    const double cos_theta = ray.y() / ray.norm();  // -view . up, camera y points down
    const double m = 1.0 - cos_theta;
    return 0.02 + 0.98 * m * m * m * m * m;
  };
  for (int y = 0; y < wet.rows; ++y)
    for (int x = 0; x < wet.cols; ++x) {
      if (!in.road_mask.at<uint8_t>(y, x)) continue;
      const double w = layers.wetness.at<float>(y, x);
      const double spec = (wet.at<cv::Vec3f>(y, x)[0] - diffuse.at<cv::Vec3f>(y, x)[0]) / (w * w);
      ASSERT_NEAR(spec, expectedFresnel(y, x) * cfg.reflected_sky[0], 2e-5) << y << " " << x;
    }
  EXPECT_GT(expectedFresnel(106, 160), 3.0 * expectedFresnel(199, 160));
}

TEST(WeatherRain, LensDropsOnlyWhenEnabled) {
  WeatherInput in = roadScene();
  RainConfig cfg;
  const cv::Mat plain = applyRain(in, cfg, 9);
  cfg.drops = 6;
  const cv::Mat drops = applyRain(in, cfg, 9);
  const cv::Mat diff = cv::abs(drops - plain) > 1e-4f;
  cv::Mat any;
  cv::transform(diff, any, cv::Matx13f(1, 1, 1));
  const int changed = cv::countNonZero(any);
  EXPECT_GT(changed, 6 * 3.14 * 6 * 6 * 0.3);
  EXPECT_LT(changed, 6 * 3.14 * 18 * 18 * 1.1);
}

TEST(WeatherRain, RejectsMismatchedBuffers) {
  WeatherInput in = roadScene();
  in.road_mask = cv::Mat::zeros(10, 10, CV_8U);
  EXPECT_THROW(applyRain(in, RainConfig{}, 1), Error);
}

}  // namespace
}  // namespace riw::weather
