#pragma once
// The camera between the rendered radiance and the written 8-bit image (domain
// randomisation): exposure with a small auto-exposure drift, lens blur and shake, cos^4
// vignetting, Poisson-Gaussian sensor noise, a white-balance error, colour saturation, the tone
// curve and JPEG-like chroma softness. Each scene draws one camera (sampleCameraEffects); each frame
// varies it (effectsAtFrame). Pure, seeded functions: the same inputs give the same bytes.
//
// Order, as in a camera: optics (blur, vignetting) and exposure act on the scene radiance,
// the sensor adds noise to the linear signal, the ISP applies white-balance gains, its colour
// matrix (saturation), the tone curve and (JPEG) chroma subsampling.
#include <opencv2/core.hpp>

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>

namespace riw {
class ConfigReader;
}

namespace riw::synth {

struct SensorNoise;

/// Per-scene camera randomisation (YAML section "scene.camera_effects").
struct CameraEffectsConfig {
  bool enabled = true;                  // false: images as before (gamma + SensorNoise only)
  double exposure_ev_mean = 0.1;        // per-scene exposure bias, EV, normal(mean, sigma):
  double exposure_ev_sigma = 0.3;       // a third of the scenes with KITTI-like saturated
                                        // sunlit areas, some darker ones
  double exposure_drift_ev = 0.05;      // per-frame auto-exposure drift amplitude, EV
  double exposure_drift_frames = 30.0;  // its time scale, frames
  double white_balance_mired_sigma = 12.0;  // per-scene white-balance error, mired (normal)
  double vignetting_corner_min = 0.70;  // cos^4 vignetting: gain at the image corner
  double vignetting_corner_max = 0.92;
  double blur_sigma_min = 0.35;         // px, Gaussian lens blur
  double blur_sigma_max = 0.75;
  double shake_blur_max = 1.2;          // px, per-frame shake: box lengths in [0, max] per axis
  double shot_noise_min = 1e-4;         // noise variance = shot * x + read^2, x linear signal
  double shot_noise_max = 5e-4;         // (1 = white): shot ~ 1 / full-well electrons
  double read_noise_min = 0.002;        // read noise sigma, linear
  double read_noise_max = 0.006;
  double saturation_min = 1.05;         // colour saturation of the ISP (KITTI's colours are
  double saturation_max = 1.4;          // strong: deep blue sky, saturated paint)
  double gamma = 2.2;                   // tone curve: display gamma ...
  double contrast_min = 0.2;            // ... then an S-curve of this strength (0 = none)
  double contrast_max = 0.5;
  double chroma_blur_min = 0.0;         // px, JPEG-like chroma softness (0 = none)
  double chroma_blur_max = 0.8;

  void read(ConfigReader section);
};

/// One camera's effects. sampleCameraEffects fills everything; effectsAtFrame turns the
/// drift and shake parameters into this frame's exposure and blur.
struct CameraEffects {
  bool enabled = false;                 // false: applyCameraEffects is the identity
  float exposure = 1.0f;                // linear gain on the radiance
  Eigen::Vector3f white_balance{1, 1, 1};  // RGB gains applied after the noise
  float vignetting_corner = 1.0f;       // cos^4 falloff, gain at the corner (1 = none)
  float blur_sigma = 0.0f;              // px, Gaussian lens blur
  float shake_x = 0.0f, shake_y = 0.0f; // px, box blur lengths of this frame (motion)
  float shot_noise = 0.0f;              // Poisson-Gaussian noise: variance = shot * x + read^2
  float read_noise = 0.0f;
  float saturation = 1.0f;              // c' = Y + saturation * (c - Y), Y the Rec.709 luminance
  float gamma = 2.2f;                   // tone curve: 255 * S(x^(1/gamma))
  float contrast = 0.0f;                // S(y) = y + contrast * (3y^2 - 2y^3 - y)
  float chroma_blur_sigma = 0.0f;       // px, blur of Cr/Cb (luma kept)
  // Per-frame variation, used by effectsAtFrame:
  float exposure_drift_ev = 0.0f;       // drift amplitude (EV)
  float drift_frames = 30.0f;           // drift time scale (frames)
  float shake_max = 0.0f;               // px, shake box lengths are uniform in [0, max]
  uint64_t seed = 0;                    // per-frame draws
};

/// Draws a scene's camera from `config` and the scene seed (enabled = config.enabled).
CameraEffects sampleCameraEffects(const CameraEffectsConfig& config, uint64_t seed);

/// The camera at frame `frame`: exposure *= 2^(drift_ev * n(frame / drift_frames)) with n a
/// smooth seeded noise in [-1, 1], shake_x, shake_y uniform in [0, shake_max].
CameraEffects effectsAtFrame(const CameraEffects& scene_camera, size_t frame);

/// CIE 1931 xy of a black body at `kelvin` (1667..25000 K; Kang et al. 2002 cubic fit of the
/// Planckian locus).
Eigen::Vector2d planckianXy(double kelvin);
/// Linear sRGB of that black body at luminance 1.
Eigen::Vector3d planckianRgb(double kelvin);
/// White-balance gains of a camera balanced for a light `shift_mired` warmer (positive) than
/// the scene's (reference 6500 K): rgb(6500 K) / rgb(T_cam), normalised to green = 1, with
/// 1e6 / T_cam = 1e6 / 6500 + shift_mired. A positive shift gives a cooler (bluer) image.
Eigen::Vector3f whiteBalanceGains(double shift_mired);

/// Natural vignetting, cos^4 of the field angle: 1 / (1 + r^2 / f^2)^2 with r the distance
/// (px) from the image centre ((w-1)/2, (h-1)/2) and f chosen so that the corner gets
/// `corner_gain`.
float vignettingGain(double u, double v, int width, int height, float corner_gain);

/// The separable blur kernel of one axis: Gaussian(sigma) convolved with a box of `box_px`
/// (fractional lengths weight the end taps); normalised to sum 1. {1} when both are 0.
cv::Mat blurKernel(float sigma, float box_px);

/// Linear RGB (CV_32FC3) through optics and sensor: blur, exposure * vignetting, noise
/// (normal, variance shot * x + read^2, seeded per pixel and channel), white balance,
/// saturation. Returns linear RGB (not clipped); a copy when !fx.enabled.
cv::Mat applyCameraEffects(const cv::Mat& linear_rgb, const CameraEffects& fx, uint64_t noise_seed);

/// Linear RGB (CV_32FC3) -> 8-bit BGR with fx's tone curve (clipped to [0, 1] first), then the
/// chroma blur in YCrCb.
cv::Mat toneMap(const cv::Mat& linear_rgb, const CameraEffects& fx);

/// The whole camera: toneMap(applyCameraEffects(...)).
cv::Mat developImage(const cv::Mat& linear_rgb, const CameraEffects& fx, uint64_t noise_seed);

/// The last stage of every written image: developImage with the scene's camera at `frame`,
/// or, when that camera is disabled, the historical toSensorImage(linear_rgb, legacy, seed).
cv::Mat cameraImage(const cv::Mat& linear_rgb, const CameraEffects& scene_camera, size_t frame, uint64_t noise_seed,
                    const SensorNoise& legacy);

}  // namespace riw::synth
