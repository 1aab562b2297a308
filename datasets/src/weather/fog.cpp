// Fog by Koschmieder's atmospheric scattering model, I = J*t + A*(1-t), t = exp(-beta*d).
#include <riw/datasets/weather/camera_weather.hpp>

#include <cmath>

#include "weather_checks.hpp"

namespace riw::weather {

double fogTransmission(double distance, double beta) {
  if (std::isnan(distance) || std::isinf(distance)) return 0.0;  // sky: only airlight
  if (distance <= 0.0) return 1.0;
  return std::exp(-beta * distance);
}

cv::Mat applyFog(const WeatherInput& in, const FogConfig& config) {
  detail::requireImage(in.linear_rgb, "fog");
  detail::requireBuffer(in.range, in.linear_rgb, CV_32F, "fog", "range", false);
  cv::Mat out(in.linear_rgb.size(), CV_32FC3);
  const double A[3] = {config.airlight[0], config.airlight[1], config.airlight[2]};
  cv::parallel_for_(cv::Range(0, in.linear_rgb.rows), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const cv::Vec3f* J = in.linear_rgb.ptr<cv::Vec3f>(y);
      const float* d = in.range.ptr<float>(y);
      cv::Vec3f* I = out.ptr<cv::Vec3f>(y);
      for (int x = 0; x < in.linear_rgb.cols; ++x) {
        const double t = fogTransmission(d[x], config.beta);
        for (int c = 0; c < 3; ++c) I[x][c] = static_cast<float>(J[x][c] * t + A[c] * (1.0 - t));
      }
    }
  });
  return out;
}

}  // namespace riw::weather
