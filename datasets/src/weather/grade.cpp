// Colour grading (illumination variants) and the per-variant dispatch.
#include <riw/datasets/weather/camera_weather.hpp>

#include <algorithm>

#include "weather_checks.hpp"

namespace riw::weather {

cv::Mat applyColourGrade(const cv::Mat& linear_rgb, const ColourGrade& g) {
  detail::requireImage(linear_rgb, "colour grade");
  const cv::Vec3f scale(static_cast<float>(g.exposure * g.tint[0]), static_cast<float>(g.exposure * g.tint[1]),
                        static_cast<float>(g.exposure * g.tint[2]));
  cv::Mat out(linear_rgb.size(), CV_32FC3);
  double sum = 0.0;  // mean luminance after exposure and tint (sequential: deterministic)
  for (int y = 0; y < linear_rgb.rows; ++y) {
    const cv::Vec3f* in = linear_rgb.ptr<cv::Vec3f>(y);
    cv::Vec3f* o = out.ptr<cv::Vec3f>(y);
    for (int x = 0; x < linear_rgb.cols; ++x) {
      o[x] = in[x].mul(scale);
      sum += luminance(o[x]);
    }
  }
  const double mean = sum / static_cast<double>(linear_rgb.total());
  for (int y = 0; y < out.rows; ++y) {
    cv::Vec3f* o = out.ptr<cv::Vec3f>(y);
    for (int x = 0; x < out.cols; ++x) {
      const double l = luminance(o[x]);
      const double grey = mean + g.contrast * (l - mean);
      for (int k = 0; k < 3; ++k) o[x][k] = static_cast<float>(std::max(0.0, grey + g.saturation * (o[x][k] - l)));
    }
  }
  return out;
}

cv::Mat applyWeather(Weather weather, const WeatherInput& in, const WeatherConfig& config, uint64_t seed) {
  switch (weather) {
    case Weather::kFog: return applyFog(in, config.fog);
    case Weather::kRain: return applyRain(in, config.rain, seed);
    case Weather::kSunset: return applyColourGrade(in.linear_rgb, config.sunset.grade);
    case Weather::kMorning: return applyColourGrade(in.linear_rgb, config.morning.grade);
    case Weather::kOvercast: return applyColourGrade(in.linear_rgb, config.overcast.grade);
    case Weather::kClear: break;
  }
  detail::requireImage(in.linear_rgb, "clear");
  return in.linear_rgb.clone();
}

LightingPreset lightingPreset(Weather weather, const WeatherConfig& config, const LightingPreset& clear) {
  switch (weather) {
    case Weather::kRain: return config.rain.light;
    case Weather::kSunset: return config.sunset.light;
    case Weather::kMorning: return config.morning.light;
    case Weather::kOvercast: return config.overcast.light;
    case Weather::kClear:
    case Weather::kFog: break;
  }
  return clear;
}

}  // namespace riw::weather
