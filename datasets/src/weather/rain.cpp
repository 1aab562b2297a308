// Rain: darkened, blurred scene; wet road (darker albedo + Fresnel reflection of the sky,
// stronger on seeded puddles); slanted streaks at random depths; optional lens drops.
#include <riw/datasets/weather/camera_weather.hpp>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>

#include "weather_checks.hpp"
#include "weather_rng.hpp"

namespace riw::weather {

namespace {

constexpr double kWaterF0 = 0.02;  // normal-incidence reflectance of water (n = 1.33)

double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

/// Smooth value noise in [0, 1) on the unit lattice.
double valueNoise(double x, double y, uint64_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
  const double tx = smoothstep(0, 1, x - fx), ty = smoothstep(0, 1, y - fy);
  const double a = detail::latticeValue(ix, iy, seed), b = detail::latticeValue(ix + 1, iy, seed);
  const double c = detail::latticeValue(ix, iy + 1, seed), d = detail::latticeValue(ix + 1, iy + 1, seed);
  return (a + (b - a) * tx) + ((c + (d - c) * tx) - (a + (b - a) * tx)) * ty;
}

/// Wetness of the road at world (x, y): damp (0.5) everywhere, 1 on puddles. Two octaves of
/// value noise thresholded so that about puddle_fraction of the road is covered.
double puddleWetness(double x, double y, const RainConfig& c, uint64_t seed) {
  const double s = 1.0 / c.puddle_scale;
  const double n = (2.0 * valueNoise(x * s, y * s, seed) + valueNoise(2.1 * x * s, 2.1 * y * s, seed + 1)) / 3.0;
  const double threshold = 1.0 - c.puddle_fraction;  // noise is roughly uniform around 0.5
  return 0.5 + 0.5 * smoothstep(threshold - 0.04, threshold + 0.04, n);
}

/// Wet road on `img` (in place): L' = L*lerp(1, wet_albedo, w) + w^2*wet_specular*F*sky (the
/// reflection is glossy and weak on a damp road, mirror-like on puddles).
void wetRoad(const WeatherInput& in, const RainConfig& c, uint64_t seed, cv::Mat& img, cv::Mat& wetness) {
  wetness = cv::Mat::zeros(img.size(), CV_32F);
  if (in.road_mask.empty()) return;
  const Eigen::Matrix3d R = in.T_world_cam.rotation();
  const Eigen::Vector3d centre = in.T_world_cam.translation();
  const bool have_range = !in.range.empty(), have_normal = !in.normal.empty();
  const double fx = in.camera.fx > 0 ? in.camera.fx : 1.0, fy = in.camera.fy > 0 ? in.camera.fy : 1.0;
  const uint64_t puddle_seed = detail::splitmix64(seed ^ 0x9D0ull);
  cv::parallel_for_(cv::Range(0, img.rows), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const uint8_t* road = in.road_mask.ptr<uint8_t>(y);
      cv::Vec3f* px = img.ptr<cv::Vec3f>(y);
      float* wet = wetness.ptr<float>(y);
      for (int x = 0; x < img.cols; ++x) {
        if (!road[x]) continue;
        const Eigen::Vector3d ray_cam((x - in.camera.cx) / fx, (y - in.camera.cy) / fy, 1.0);
        const Eigen::Vector3d view = (R * ray_cam).normalized();  // camera -> surface, world
        Eigen::Vector3d n(0, 0, 1);
        if (have_normal) {
          const cv::Vec3f nv = in.normal.at<cv::Vec3f>(y, x);
          if (nv.dot(nv) > 0.25f) n = Eigen::Vector3d(nv[0], nv[1], nv[2]).normalized();
        }
        const double cos_theta = std::clamp(-view.dot(n), 0.0, 1.0);
        double w = 0.5 + 0.5 * c.puddle_fraction;  // no position: the mean wetness
        if (have_range) {
          const float d = in.range.at<float>(y, x);
          if (std::isfinite(d)) {
            const Eigen::Vector3d p = centre + static_cast<double>(d) * view;
            w = puddleWetness(p.x(), p.y(), c, puddle_seed);
          }
        }
        const double albedo = 1.0 + w * (c.wet_albedo - 1.0);
        const double spec = w * w * c.wet_specular * schlickFresnel(cos_theta, kWaterF0);
        for (int k = 0; k < 3; ++k) px[x][k] = static_cast<float>(px[x][k] * albedo + spec * c.reflected_sky[k]);
        wet[x] = static_cast<float>(w);
      }
    }
  });
}

/// Streaks in three depth layers; a layer is hidden where a surface is nearer than its depth.
cv::Mat rainStreaks(const WeatherInput& in, const RainConfig& c, uint64_t seed, cv::Size size) {
  constexpr int kLayers = 3;
  const std::array<double, kLayers + 1> depth_edges{0.5, 2.0, 5.0, 10.0};  // m
  std::array<cv::Mat, kLayers> layers;
  for (auto& l : layers) l = cv::Mat::zeros(size, CV_8U);
  detail::Rng rng(seed, 0x5743ull);
  const double area_mpx = static_cast<double>(size.area()) * 1e-6;
  const int count = static_cast<int>(std::lround(c.streak_density * area_mpx));
  for (int i = 0; i < count; ++i) {
    const double z = rng.uniform(depth_edges.front(), depth_edges.back());
    const double near = (depth_edges.back() - z) / (depth_edges.back() - depth_edges.front());  // 1 = nearest
    const double length = c.streak_length_min + (c.streak_length_max - c.streak_length_min) * near * rng.uniform(0.7, 1.0);
    const double opacity =
        c.streak_opacity_min + (c.streak_opacity_max - c.streak_opacity_min) * (0.5 * near + 0.5 * rng.uniform());
    const double angle = (c.streak_angle_deg + c.streak_angle_jitter_deg * rng.uniform(-1.0, 1.0)) * M_PI / 180.0;
    const double du = std::sin(angle) * length, dv = std::cos(angle) * length;
    const double u0 = rng.uniform(-std::abs(du), size.width + std::abs(du));
    const double v0 = rng.uniform(-dv, static_cast<double>(size.height));
    const int thickness = near > 0.85 ? 2 : 1;
    int layer = 0;
    while (layer + 1 < kLayers && z >= depth_edges[layer + 1]) ++layer;
    constexpr int kShift = 4;  // sub-pixel end points
    const auto fix = [](double v) { return static_cast<int>(std::lround(v * (1 << kShift))); };
    cv::line(layers[layer], cv::Point(fix(u0), fix(v0)), cv::Point(fix(u0 + du), fix(v0 + dv)),
             cv::Scalar(std::round(255.0 * opacity)), thickness, cv::LINE_AA, kShift);
  }
  cv::Mat alpha = cv::Mat::zeros(size, CV_32F);  // 1 - prod(1 - a_layer)
  for (int l = 0; l < kLayers; ++l) {
    cv::GaussianBlur(layers[l], layers[l], cv::Size(3, 3), 0.6);  // motion-blurred edges
    for (int y = 0; y < size.height; ++y) {
      const uint8_t* a = layers[l].ptr<uint8_t>(y);
      const float* d = in.range.empty() ? nullptr : in.range.ptr<float>(y);
      float* out = alpha.ptr<float>(y);
      for (int x = 0; x < size.width; ++x) {
        if (!a[x]) continue;
        if (d && std::isfinite(d[x]) && d[x] < depth_edges[l]) continue;  // occluded drop
        const float al = a[x] * (1.0f / 255.0f);
        out[x] = 1.0f - (1.0f - out[x]) * (1.0f - al);
      }
    }
  }
  return alpha;
}

/// Lens drops: each shows a blurred, inverted and magnified view of what lies around it.
void lensDrops(const RainConfig& c, uint64_t seed, cv::Mat& img) {
  if (c.drops <= 0) return;
  cv::Mat blurred;
  cv::GaussianBlur(img, blurred, cv::Size(0, 0), 3.0);
  detail::Rng rng(seed, 0xD409ull);
  for (int i = 0; i < c.drops; ++i) {
    const double cx = rng.uniform(0, img.cols), cy = rng.uniform(0, img.rows);
    const double r = rng.uniform(c.drop_radius_min, c.drop_radius_max);
    const int x0 = std::max(0, static_cast<int>(cx - r)), x1 = std::min(img.cols - 1, static_cast<int>(cx + r));
    const int y0 = std::max(0, static_cast<int>(cy - r)), y1 = std::min(img.rows - 1, static_cast<int>(cy + r));
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const double dx = (x - cx) / r, dy = (y - cy) / r, rho2 = dx * dx + dy * dy;
        if (rho2 >= 1.0) continue;
        const int sx = std::clamp(static_cast<int>(cx - dx * r * 2.0), 0, img.cols - 1);
        const int sy = std::clamp(static_cast<int>(cy - dy * r * 2.0 - r), 0, img.rows - 1);
        const double a = 1.0 - smoothstep(0.8, 1.0, std::sqrt(rho2));
        const double rim = 0.12 * smoothstep(0.6, 0.95, std::sqrt(rho2));
        cv::Vec3f& p = img.at<cv::Vec3f>(y, x);
        const cv::Vec3f& s = blurred.at<cv::Vec3f>(sy, sx);
        for (int k = 0; k < 3; ++k)
          p[k] = static_cast<float>(p[k] * (1.0 - a) + a * (0.9 * s[k] + rim * c.streak_radiance[k]));
      }
    }
  }
}

}  // namespace

cv::Mat applyRain(const WeatherInput& in, const RainConfig& config, uint64_t seed, RainLayers* layers) {
  detail::requireImage(in.linear_rgb, "rain");
  detail::requireBuffer(in.range, in.linear_rgb, CV_32F, "rain", "range", true);
  detail::requireBuffer(in.road_mask, in.linear_rgb, CV_8U, "rain", "road_mask", true);
  detail::requireBuffer(in.normal, in.linear_rgb, CV_32FC3, "rain", "normal", true);
  cv::Mat img = in.linear_rgb * config.darken;
  cv::Mat wetness;
  wetRoad(in, config, seed, img, wetness);
  if (config.blur_sigma > 0) cv::GaussianBlur(img, img, cv::Size(0, 0), config.blur_sigma);
  const cv::Mat alpha = rainStreaks(in, config, seed, img.size());
  for (int y = 0; y < img.rows; ++y) {
    const float* a = alpha.ptr<float>(y);
    cv::Vec3f* p = img.ptr<cv::Vec3f>(y);
    for (int x = 0; x < img.cols; ++x) {
      if (a[x] <= 0.f) continue;
      for (int k = 0; k < 3; ++k)
        p[x][k] = p[x][k] * (1.f - a[x]) + a[x] * static_cast<float>(config.streak_radiance[k]);
    }
  }
  lensDrops(config, seed, img);
  if (layers) {
    layers->streak_alpha = alpha;
    layers->wetness = wetness;
  }
  return img;
}

}  // namespace riw::weather
