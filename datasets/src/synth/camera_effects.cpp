// Camera effects: per-scene / per-frame draws, the optics + sensor stage on linear RGB and the
// tone curve. Blur is separable (cv::sepFilter2D), the tone curve a table, noise a per-pixel
// hash (independent of thread scheduling).
#include <riw/datasets/synth/camera_effects.hpp>

#include <riw/core/config.hpp>
#include <riw/datasets/synth/renderer.hpp>

#include <opencv2/imgproc.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "random.hpp"

namespace riw::synth {
namespace {

constexpr double kReferenceKelvin = 6500.0;

/// Smooth seeded noise in [-1, 1] of a real argument (value noise, smoothstep interpolation).
double driftNoise(double t, uint64_t seed) {
  const double f = std::floor(t);
  const auto i = static_cast<int64_t>(f);
  const double a = hashToUnit(hashCombine(seed, static_cast<uint64_t>(i)));
  const double b = hashToUnit(hashCombine(seed, static_cast<uint64_t>(i + 1)));
  const double s = t - f, w = s * s * (3.0 - 2.0 * s);
  return 2.0 * (a + (b - a) * w) - 1.0;
}

double clampedNormal(Rng& rng, double mean, double sigma) { return mean + sigma * std::clamp(rng.normal(), -3.0, 3.0); }

}  // namespace

void CameraEffectsConfig::read(ConfigReader r) {
  r.get("enabled", enabled);
  r.get("exposure_ev_mean", exposure_ev_mean, -4.0, 4.0);
  r.get("exposure_ev_sigma", exposure_ev_sigma, 0.0, 2.0);
  r.get("exposure_drift_ev", exposure_drift_ev, 0.0, 1.0);
  r.get("exposure_drift_frames", exposure_drift_frames, 1.0, 1e5);
  r.get("white_balance_mired_sigma", white_balance_mired_sigma, 0.0, 50.0);
  r.get("vignetting_corner_min", vignetting_corner_min, 0.1, 1.0);
  r.get("vignetting_corner_max", vignetting_corner_max, vignetting_corner_min, 1.0);
  r.get("blur_sigma_min", blur_sigma_min, 0.0, 5.0);
  r.get("blur_sigma_max", blur_sigma_max, blur_sigma_min, 5.0);
  r.get("shake_blur_max", shake_blur_max, 0.0, 10.0);
  r.get("shot_noise_min", shot_noise_min, 0.0, 0.1);
  r.get("shot_noise_max", shot_noise_max, shot_noise_min, 0.1);
  r.get("read_noise_min", read_noise_min, 0.0, 0.2);
  r.get("read_noise_max", read_noise_max, read_noise_min, 0.2);
  r.get("saturation_min", saturation_min, 0.0, 3.0);
  r.get("saturation_max", saturation_max, saturation_min, 3.0);
  r.get("gamma", gamma, 0.5, 5.0);
  r.get("contrast_min", contrast_min, 0.0, 1.0);
  r.get("contrast_max", contrast_max, contrast_min, 1.0);
  r.get("chroma_blur_min", chroma_blur_min, 0.0, 5.0);
  r.get("chroma_blur_max", chroma_blur_max, chroma_blur_min, 5.0);
}

CameraEffects sampleCameraEffects(const CameraEffectsConfig& c, uint64_t seed) {
  CameraEffects fx;
  if (!c.enabled) return fx;
  Rng rng(seed ^ 0xCA3E7AFF00ull);
  fx.enabled = true;
  fx.exposure = static_cast<float>(std::exp2(clampedNormal(rng, c.exposure_ev_mean, c.exposure_ev_sigma)));
  fx.white_balance = whiteBalanceGains(clampedNormal(rng, 0.0, c.white_balance_mired_sigma));
  fx.vignetting_corner = static_cast<float>(rng.uniform(c.vignetting_corner_min, c.vignetting_corner_max));
  fx.blur_sigma = static_cast<float>(rng.uniform(c.blur_sigma_min, c.blur_sigma_max));
  fx.shot_noise = static_cast<float>(rng.uniform(c.shot_noise_min, c.shot_noise_max));
  fx.read_noise = static_cast<float>(rng.uniform(c.read_noise_min, c.read_noise_max));
  fx.saturation = static_cast<float>(rng.uniform(c.saturation_min, c.saturation_max));
  fx.gamma = static_cast<float>(c.gamma);
  fx.contrast = static_cast<float>(rng.uniform(c.contrast_min, c.contrast_max));
  fx.chroma_blur_sigma = static_cast<float>(rng.uniform(c.chroma_blur_min, c.chroma_blur_max));
  fx.exposure_drift_ev = static_cast<float>(c.exposure_drift_ev);
  fx.drift_frames = static_cast<float>(c.exposure_drift_frames);
  fx.shake_max = static_cast<float>(c.shake_blur_max);
  fx.seed = rng.next();
  return fx;
}

CameraEffects effectsAtFrame(const CameraEffects& s, size_t frame) {
  CameraEffects fx = s;
  if (!s.enabled) return fx;
  const double t = static_cast<double>(frame) / std::max(1e-3, static_cast<double>(s.drift_frames));
  fx.exposure = static_cast<float>(s.exposure * std::exp2(s.exposure_drift_ev * driftNoise(t, s.seed)));
  fx.shake_x = static_cast<float>(s.shake_max * hashToUnit(hash3(s.seed, frame, 1)));
  fx.shake_y = static_cast<float>(s.shake_max * hashToUnit(hash3(s.seed, frame, 2)));
  fx.exposure_drift_ev = 0.0f;
  fx.shake_max = 0.0f;
  return fx;
}

Eigen::Vector2d planckianXy(double T) {
  T = std::clamp(T, 1667.0, 25000.0);
  const double a = 1e3 / T, a2 = a * a, a3 = a2 * a;  // Kang et al. fit in 10^3 / T
  const double x = T <= 4000.0 ? -0.2661239 * a3 - 0.2343589 * a2 + 0.8776956 * a + 0.179910
                               : -3.0258469 * a3 + 2.1070379 * a2 + 0.2226347 * a + 0.240390;
  const double x2 = x * x, x3 = x2 * x;
  double y;
  if (T <= 2222.0)
    y = -1.1063814 * x3 - 1.34811020 * x2 + 2.18555832 * x - 0.20219683;
  else if (T <= 4000.0)
    y = -0.9549476 * x3 - 1.37418593 * x2 + 2.09137015 * x - 0.16748867;
  else
    y = 3.0817580 * x3 - 5.87338670 * x2 + 3.75112997 * x - 0.37001483;
  return {x, y};
}

Eigen::Vector3d planckianRgb(double kelvin) {
  const Eigen::Vector2d xy = planckianXy(kelvin);
  const Eigen::Vector3d XYZ(xy.x() / xy.y(), 1.0, (1.0 - xy.x() - xy.y()) / xy.y());
  Eigen::Matrix3d M;  // XYZ -> linear sRGB (D65)
  M << 3.2406, -1.5372, -0.4986, -0.9689, 1.8758, 0.0415, 0.0557, -0.2040, 1.0570;
  return M * XYZ;
}

Eigen::Vector3f whiteBalanceGains(double shift_mired) {
  const double t_cam = 1e6 / std::max(1e6 / kReferenceKelvin + shift_mired, 1.0);
  const Eigen::Vector3d g = planckianRgb(kReferenceKelvin).cwiseQuotient(planckianRgb(t_cam));
  return (g / g.y()).cast<float>();
}

float vignettingGain(double u, double v, int width, int height, float corner_gain) {
  const double cx = 0.5 * (width - 1), cy = 0.5 * (height - 1), rc2 = cx * cx + cy * cy;
  if (corner_gain >= 1.0f || rc2 <= 0.0) return 1.0f;
  const double k = (1.0 / std::sqrt(static_cast<double>(corner_gain)) - 1.0) / rc2;  // 1 / f^2
  const double q = 1.0 + k * ((u - cx) * (u - cx) + (v - cy) * (v - cy));
  return static_cast<float>(1.0 / (q * q));
}

cv::Mat blurKernel(float sigma, float box_px) {
  // Gaussian taps.
  std::vector<double> g{1.0};
  if (sigma > 0.05f) {
    const int r = static_cast<int>(std::ceil(3.0 * sigma));
    g.assign(static_cast<size_t>(2 * r + 1), 0.0);
    for (int i = -r; i <= r; ++i) g[static_cast<size_t>(i + r)] = std::exp(-0.5 * i * i / (double(sigma) * sigma));
  }
  // Box of length L as a continuous shift of the linearly interpolated image: the mean of the
  // hat function over [-L/2, L/2] (64 sub-samples), so fractional lengths blur smoothly.
  std::vector<double> b{1.0};
  if (box_px > 0.01f) {
    const int r = static_cast<int>(std::ceil(0.5 * box_px)) + 1;
    b.assign(static_cast<size_t>(2 * r + 1), 0.0);
    constexpr int kSub = 64;
    for (int s = 0; s < kSub; ++s) {
      const double x = (-0.5 + (s + 0.5) / kSub) * box_px;
      for (int i = -r; i <= r; ++i) b[static_cast<size_t>(i + r)] += std::max(0.0, 1.0 - std::abs(i - x)) / kSub;
    }
  }
  std::vector<double> k(g.size() + b.size() - 1, 0.0);
  for (size_t i = 0; i < g.size(); ++i)
    for (size_t j = 0; j < b.size(); ++j) k[i + j] += g[i] * b[j];
  double sum = 0.0;
  for (double w : k) sum += w;
  cv::Mat out(1, static_cast<int>(k.size()), CV_32F);
  for (size_t i = 0; i < k.size(); ++i) out.at<float>(0, static_cast<int>(i)) = static_cast<float>(k[i] / sum);
  return out;
}

cv::Mat applyCameraEffects(const cv::Mat& linear_rgb, const CameraEffects& fx, uint64_t noise_seed) {
  CV_Assert(linear_rgb.type() == CV_32FC3);
  if (!fx.enabled) return linear_rgb.clone();
  cv::Mat img;
  const cv::Mat kx = blurKernel(fx.blur_sigma, fx.shake_x), ky = blurKernel(fx.blur_sigma, fx.shake_y);
  if (kx.cols > 1 || ky.cols > 1)
    cv::sepFilter2D(linear_rgb, img, CV_32F, kx, ky, cv::Point(-1, -1), 0.0, cv::BORDER_REFLECT_101);
  else
    img = linear_rgb.clone();
  const int w = img.cols, h = img.rows;
  const double cx = 0.5 * (w - 1), cy = 0.5 * (h - 1), rc2 = cx * cx + cy * cy;
  const bool vignette = fx.vignetting_corner < 1.0f && rc2 > 0.0;
  const double inv_f2 = vignette ? (1.0 / std::sqrt(static_cast<double>(fx.vignetting_corner)) - 1.0) / rc2 : 0.0;
  const float shot = fx.shot_noise, read2 = fx.read_noise * fx.read_noise;
  const bool noisy = shot > 0.0f || read2 > 0.0f;
  const uint64_t base = splitmix64(noise_seed ^ 0x5E11ull);
  const Eigen::Vector3f& wb = fx.white_balance;
  const float sat = fx.saturation;
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 8), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v < rows.end(); ++v) {
      auto* p = img.ptr<cv::Vec3f>(v);
      const double dy2 = (v - cy) * (v - cy);
      for (int u = 0; u < w; ++u) {
        float gain = fx.exposure;
        if (vignette) {
          const double q = 1.0 + inv_f2 * ((u - cx) * (u - cx) + dy2);
          gain *= static_cast<float>(1.0 / (q * q));
        }
        const uint64_t idx = 3 * (static_cast<uint64_t>(v) * static_cast<uint64_t>(w) + static_cast<uint64_t>(u));
        for (int c = 0; c < 3; ++c) {
          float x = p[u][c] * gain;
          if (noisy) x += std::sqrt(shot * std::max(x, 0.0f) + read2) * hashToNormalFast(splitmix64(base + idx + static_cast<uint64_t>(c)));
          p[u][c] = x * wb[c];
        }
        if (sat != 1.0f) {
          const float y = 0.2126f * p[u][0] + 0.7152f * p[u][1] + 0.0722f * p[u][2];
          for (int c = 0; c < 3; ++c) p[u][c] = y + sat * (p[u][c] - y);
        }
      }
    }
  });
  return img;
}

cv::Mat toneMap(const cv::Mat& linear_rgb, const CameraEffects& fx) {
  CV_Assert(linear_rgb.type() == CV_32FC3);
  constexpr int kLut = 4096;
  std::vector<float> lut(kLut + 2);
  const double inv_gamma = 1.0 / std::max(static_cast<double>(fx.gamma), 0.1);
  for (int i = 0; i <= kLut + 1; ++i) {
    const double y = std::pow(std::min(1.0, static_cast<double>(i) / kLut), inv_gamma);
    lut[static_cast<size_t>(i)] = static_cast<float>(255.0 * (y + fx.contrast * (y * y * (3.0 - 2.0 * y) - y)));
  }
  cv::Mat out(linear_rgb.size(), CV_8UC3);
  tbb::parallel_for(tbb::blocked_range<int>(0, linear_rgb.rows, 8), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v < rows.end(); ++v) {
      const auto* in = linear_rgb.ptr<cv::Vec3f>(v);
      auto* o = out.ptr<cv::Vec3b>(v);
      for (int u = 0; u < linear_rgb.cols; ++u)
        for (int c = 0; c < 3; ++c) {
          const float x = std::clamp(in[u][c], 0.0f, 1.0f) * kLut;
          const int i = static_cast<int>(x);
          const float f = x - static_cast<float>(i);
          const float val = lut[static_cast<size_t>(i)] + f * (lut[static_cast<size_t>(i) + 1] - lut[static_cast<size_t>(i)]);
          o[u][2 - c] = static_cast<uint8_t>(std::clamp(static_cast<int>(std::lround(val)), 0, 255));  // RGB -> BGR
        }
    }
  });
  if (fx.enabled && fx.chroma_blur_sigma > 0.05f) {  // chroma subsampling: colour edges soften, luma stays
    cv::Mat ycrcb;
    cv::cvtColor(out, ycrcb, cv::COLOR_BGR2YCrCb);
    std::vector<cv::Mat> ch;
    cv::split(ycrcb, ch);
    const double s = fx.chroma_blur_sigma;
    cv::GaussianBlur(ch[1], ch[1], cv::Size(0, 0), s, s, cv::BORDER_REFLECT_101);
    cv::GaussianBlur(ch[2], ch[2], cv::Size(0, 0), s, s, cv::BORDER_REFLECT_101);
    cv::merge(ch, ycrcb);
    cv::cvtColor(ycrcb, out, cv::COLOR_YCrCb2BGR);
  }
  return out;
}

cv::Mat developImage(const cv::Mat& linear_rgb, const CameraEffects& fx, uint64_t noise_seed) {
  return toneMap(applyCameraEffects(linear_rgb, fx, noise_seed), fx);
}

cv::Mat cameraImage(const cv::Mat& linear_rgb, const CameraEffects& scene_camera, size_t frame, uint64_t noise_seed,
                    const SensorNoise& legacy) {
  if (!scene_camera.enabled) return toSensorImage(linear_rgb, legacy, noise_seed);
  return developImage(linear_rgb, effectsAtFrame(scene_camera, frame), noise_seed);
}

}  // namespace riw::synth
