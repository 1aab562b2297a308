// Relighting a render without re-rendering it: invert the renderer's Lambertian shading to get
// the albedo, shade it again under the new light (no new cast shadows — an approximation).
#include <riw/datasets/weather/camera_weather.hpp>

#include <algorithm>
#include <cmath>

#include "weather_checks.hpp"

namespace riw::weather {

Eigen::Vector3d sunDirection(const LightingPreset& l) {
  const double e = l.sun_elevation_deg * M_PI / 180.0, a = l.sun_azimuth_deg * M_PI / 180.0;
  return Eigen::Vector3d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
}

namespace {
cv::Vec3f irradiance(const LightingPreset& l, const Eigen::Vector3d& sun, const Eigen::Vector3d& n, bool sun_visible) {
  const double hemi = 0.55 + 0.45 * n.z();
  const double ndl = sun_visible ? std::max(0.0, n.dot(sun)) : 0.0;
  cv::Vec3f e;
  for (int k = 0; k < 3; ++k) e[k] = static_cast<float>(l.ambient[k] * hemi + l.sun_colour[k] * ndl);
  return e;
}
}  // namespace

cv::Vec3f shadingIrradiance(const LightingPreset& l, const Eigen::Vector3d& n, bool sun_visible) {
  return irradiance(l, sunDirection(l), n, sun_visible);
}

cv::Vec3f skyRadiance(const LightingPreset& l, const Eigen::Vector3d& d) {
  const double up = std::sqrt(std::clamp(d.z(), 0.0, 1.0));
  cv::Vec3f c;
  for (int k = 0; k < 3; ++k) c[k] = static_cast<float>(l.sky_horizon[k] + (l.sky_zenith[k] - l.sky_horizon[k]) * up);
  return c;
}

cv::Mat relightApproximate(const WeatherInput& in, const LightingPreset& from, const LightingPreset& to) {
  detail::requireImage(in.linear_rgb, "relight");
  detail::requireBuffer(in.range, in.linear_rgb, CV_32F, "relight", "range", false);
  detail::requireBuffer(in.normal, in.linear_rgb, CV_32FC3, "relight", "normal", false);
  detail::requireBuffer(in.sun_visible, in.linear_rgb, CV_8U, "relight", "sun_visible", true);
  const Eigen::Matrix3d R = in.T_world_cam.rotation();
  const Eigen::Vector3d l_from = sunDirection(from), l_to = sunDirection(to);
  const double fx = in.camera.fx > 0 ? in.camera.fx : 1.0, fy = in.camera.fy > 0 ? in.camera.fy : 1.0;
  cv::Mat out(in.linear_rgb.size(), CV_32FC3);
  cv::parallel_for_(cv::Range(0, out.rows), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const cv::Vec3f* L = in.linear_rgb.ptr<cv::Vec3f>(y);
      const cv::Vec3f* N = in.normal.ptr<cv::Vec3f>(y);
      const float* d = in.range.ptr<float>(y);
      const uint8_t* vis = in.sun_visible.empty() ? nullptr : in.sun_visible.ptr<uint8_t>(y);
      cv::Vec3f* o = out.ptr<cv::Vec3f>(y);
      for (int x = 0; x < out.cols; ++x) {
        if (!std::isfinite(d[x])) {  // sky
          const Eigen::Vector3d ray((x - in.camera.cx) / fx, (y - in.camera.cy) / fy, 1.0);
          o[x] = skyRadiance(to, (R * ray).normalized());
          continue;
        }
        const Eigen::Vector3d n(N[x][0], N[x][1], N[x][2]);
        const bool lit_before = vis ? vis[x] != 0 : n.dot(l_from) > 0;
        const cv::Vec3f e_from = irradiance(from, l_from, n, lit_before);
        const cv::Vec3f e_to = irradiance(to, l_to, n, true);
        for (int k = 0; k < 3; ++k) o[x][k] = L[x][k] * e_to[k] / std::max(e_from[k], 1e-4f);
      }
    }
  });
  return out;
}

}  // namespace riw::weather
