// Illumination grades (overcast, sunset, morning), the variant dispatch and the config.
#include <gtest/gtest.h>

#include <riw/core/error.hpp>
#include <riw/datasets/weather/camera_weather.hpp>

#include <cmath>

namespace riw::weather {
namespace {

cv::Mat colourfulImage(cv::Size size = {160, 90}) {
  cv::Mat img(size, CV_32FC3);
  cv::RNG rng(11);
  rng.fill(img, cv::RNG::UNIFORM, cv::Scalar::all(0.1), cv::Scalar::all(0.7));
  return img;
}

struct Stats {
  double luminance_std = 0, chroma = 0, mean_luminance = 0;
};
Stats stats(const cv::Mat& rgb) {
  double sum = 0, sum2 = 0, chroma = 0;
  for (int y = 0; y < rgb.rows; ++y)
    for (int x = 0; x < rgb.cols; ++x) {
      const cv::Vec3f p = rgb.at<cv::Vec3f>(y, x);
      const double l = luminance(p);
      sum += l;
      sum2 += l * l;
      chroma += std::sqrt((p[0] - l) * (p[0] - l) + (p[1] - l) * (p[1] - l) + (p[2] - l) * (p[2] - l));
    }
  const double n = static_cast<double>(rgb.total());
  return {std::sqrt(sum2 / n - (sum / n) * (sum / n)), chroma / n, sum / n};
}

TEST(WeatherGrade, ContrastAndSaturationScaleExactly) {
  const cv::Mat img = colourfulImage();
  ColourGrade g;
  g.contrast = 0.6;
  g.saturation = 0.4;
  const Stats before = stats(img), after = stats(applyColourGrade(img, g));
  EXPECT_NEAR(after.mean_luminance, before.mean_luminance, 1e-6);  // pivot is the mean
  EXPECT_NEAR(after.luminance_std / before.luminance_std, 0.6, 1e-4);
  EXPECT_NEAR(after.chroma / before.chroma, 0.4, 1e-4);
  // Identity grade leaves the image unchanged (to float rounding).
  EXPECT_LT(cv::norm(applyColourGrade(img, ColourGrade{}), img, cv::NORM_INF), 1e-6);
}

TEST(WeatherGrade, OvercastLowersContrastAndSaturation) {
  const cv::Mat img = colourfulImage();
  WeatherInput in;
  in.linear_rgb = img;
  const Stats before = stats(img), after = stats(applyWeather(Weather::kOvercast, in, WeatherConfig{}, 0));
  EXPECT_LT(after.luminance_std, 0.8 * before.luminance_std);
  EXPECT_LT(after.chroma, 0.7 * before.chroma);
  // Overcast light is ambient only: no sun, no shadows.
  const LightingPreset l = lightingPreset(Weather::kOvercast, WeatherConfig{}, LightingPreset{});
  EXPECT_EQ(l.sun_colour[0] + l.sun_colour[1] + l.sun_colour[2], 0.0);
  EXPECT_FALSE(l.shadows);
}

TEST(WeatherGrade, SunsetIsWarmMorningIsCoolBothLowSun) {
  const WeatherConfig cfg;
  const LightingPreset clear;
  const LightingPreset sunset = lightingPreset(Weather::kSunset, cfg, clear);
  const LightingPreset morning = lightingPreset(Weather::kMorning, cfg, clear);
  EXPECT_LT(sunset.sun_elevation_deg, 15.0);
  EXPECT_LT(morning.sun_elevation_deg, 15.0);
  EXPECT_GT(sunset.sun_colour[0], 1.5 * sunset.sun_colour[2]);   // red > blue: warm
  EXPECT_GT(morning.sun_colour[2], morning.sun_colour[0]);      // blue > red: cool
  // Long shadows: a 10 m pole casts a shadow of 10 / tan(elevation) metres.
  EXPECT_GT(10.0 / std::tan(sunset.sun_elevation_deg * M_PI / 180.0), 50.0);
  // Clear and fog keep the scene's own light.
  EXPECT_EQ(lightingPreset(Weather::kFog, cfg, clear).sun_elevation_deg, clear.sun_elevation_deg);
  // The grades tint: sunset raises red relative to blue, morning the reverse.
  WeatherInput in;
  in.linear_rgb = cv::Mat(8, 8, CV_32FC3, cv::Scalar::all(0.3));
  const cv::Vec3f s = applyWeather(Weather::kSunset, in, cfg, 0).at<cv::Vec3f>(0, 0);
  const cv::Vec3f m = applyWeather(Weather::kMorning, in, cfg, 0).at<cv::Vec3f>(0, 0);
  EXPECT_GT(s[0], s[2]);
  EXPECT_GT(m[2], m[0]);
  EXPECT_EQ(cv::norm(applyWeather(Weather::kClear, in, cfg, 0), in.linear_rgb, cv::NORM_INF), 0.0);
}

TEST(WeatherConfigTest, NamesRoundTripAndErrors) {
  for (Weather w : allWeathers()) EXPECT_EQ(parseWeather(weatherName(w)), w);
  EXPECT_EQ(allWeathers().size(), 6u);
  EXPECT_EQ(imageFolder(Weather::kClear), "image_2");
  EXPECT_EQ(imageFolder(Weather::kFog), "image_2_fog");
  const auto list = parseWeatherList("fog, rain,fog");
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[1], Weather::kRain);
  EXPECT_TRUE(parseWeatherList("").empty());
  try {
    parseWeather("snow");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown weather 'snow'"), std::string::npos);
  }
  EXPECT_THROW(parseWeatherList("fog,,rain"), Error);
}

TEST(WeatherConfigTest, ReadsYamlOverDefaultsAndRejectsBadKeys) {
  ConfigReader r = ConfigReader::fromString(
      "fog:\n  beta: 0.05\n  airlight: [0.5, 0.6, 0.7]\nrain:\n  drops: 4\n  light:\n    shadows: true\n"
      "overcast:\n  grade:\n    contrast: 0.3\nlidar:\n  fog_alpha: 0.01\n",
      "w.yaml");
  const WeatherConfig c = readWeatherConfig(r);
  r.finish();
  EXPECT_EQ(c.fog.beta, 0.05);
  EXPECT_EQ(c.fog.airlight[2], 0.7);
  EXPECT_EQ(c.rain.drops, 4);
  EXPECT_TRUE(c.rain.light.shadows);
  EXPECT_EQ(c.overcast.grade.contrast, 0.3);
  EXPECT_EQ(c.overcast.grade.saturation, OvercastConfig::gradeDefaults().saturation);
  EXPECT_EQ(c.lidar.fog_alpha, 0.01);
  EXPECT_EQ(c.sunset.light.sun_elevation_deg, IlluminationConfig::sunsetDefaults().light.sun_elevation_deg);

  ConfigReader unknown = ConfigReader::fromString("fog:\n  betta: 0.05\n", "w.yaml");
  readWeatherConfig(unknown);
  try {
    unknown.finish();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("w.yaml:2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("fog.betta"), std::string::npos) << e.what();
  }
  EXPECT_THROW(readWeatherConfig(ConfigReader::fromString("fog:\n  beta: -1\n")), Error);
  EXPECT_THROW(readWeatherConfig(ConfigReader::fromString("fog:\n  airlight: [1, 2]\n")), Error);
  EXPECT_THROW(readWeatherConfig(ConfigReader::fromString("fog:\n  airlight: [1, -2, 1]\n")), Error);
}

}  // namespace
}  // namespace riw::weather
