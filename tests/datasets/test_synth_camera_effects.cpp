// Camera effects against known answers on constructed images: cos^4 vignetting, white-balance
// gains from the CIE Planckian locus, Poisson-Gaussian noise statistics, blur, the tone curve,
// determinism and the disabled identity; and the writer keeps masks, labels and LiDAR.
#include <gtest/gtest.h>
#include <riw/core/config.hpp>
#include <riw/datasets/synth/camera_effects.hpp>
#include <riw/datasets/synth/generator.hpp>
#include <riw/datasets/synth/renderer.hpp>
#include <riw/datasets/synth/sequence_writer.hpp>

#include <cmath>

namespace {

using namespace riw;
using namespace riw::synth;

/// Only the effects a test names: no blur, noise, vignetting, unit gains.
CameraEffects plainCamera() {
  CameraEffects fx;
  fx.enabled = true;
  return fx;
}

cv::Mat texturedImage(int w = 96, int h = 64) {
  cv::Mat img(h, w, CV_32FC3);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      img.at<cv::Vec3f>(v, u) = cv::Vec3f(0.1f + 0.8f * float((u / 8 + v / 8) % 2), 0.05f + 0.009f * float(u), 0.6f - 0.008f * float(v));
  return img;
}

TEST(CameraEffects, VignettingKeepsTheCentreAndScalesTheCornerByTheCos4Law) {
  const cv::Mat img(61, 101, CV_32FC3, cv::Scalar::all(0.5));
  CameraEffects fx = plainCamera();
  fx.vignetting_corner = 0.8f;
  const cv::Mat out = applyCameraEffects(img, fx, 1);
  EXPECT_FLOAT_EQ(out.at<cv::Vec3f>(30, 50)[1], 0.5f);  // the centre (50, 30)
  for (const cv::Point c : {cv::Point(0, 0), cv::Point(100, 0), cv::Point(0, 60), cv::Point(100, 60)})
    EXPECT_NEAR(out.at<cv::Vec3f>(c)[0], 0.4f, 1e-6) << c;
  // (80, 10): r^2 = 30^2 + 20^2 = 1300, corner r^2 = 3400; 1/f^2 = (0.8^-1/2 - 1) / 3400,
  // gain = 1 / (1 + 1300/f^2)^2 = 0.91550.
  EXPECT_NEAR(vignettingGain(80, 10, 101, 61, 0.8f), 0.91550, 2e-5);
  EXPECT_NEAR(out.at<cv::Vec3f>(10, 80)[2], 0.5 * 0.91550, 1e-5);
}

TEST(CameraEffects, WhiteBalanceGainsFollowThePlanckianLocus) {
  // Kang's fit against the CIE table: 6500 K (0.3135, 0.3237), 5000 K (0.3451, 0.3516).
  EXPECT_NEAR(planckianXy(6500).x(), 0.3135, 2e-4);
  EXPECT_NEAR(planckianXy(6500).y(), 0.3237, 2e-4);
  EXPECT_NEAR(planckianXy(5000).x(), 0.3451, 2e-4);
  EXPECT_NEAR(planckianXy(3000).x(), 0.4369, 5e-4);  // the fit is good to ~3e-4 there
  // A camera balanced for 5000 K under 6500 K light (+46.15 mired): gains rgb(6500)/rgb(5000)
  // through the sRGB matrix, by hand: R 0.8396, G 1, B 1.3260.
  const Eigen::Vector3f g = whiteBalanceGains(1e6 / 5000.0 - 1e6 / 6500.0);
  EXPECT_NEAR(g.x(), 0.8396, 3e-3);
  EXPECT_FLOAT_EQ(g.y(), 1.0f);
  EXPECT_NEAR(g.z(), 1.3260, 3e-3);
  EXPECT_NEAR((whiteBalanceGains(0.0) - Eigen::Vector3f::Ones()).norm(), 0.0, 1e-6);
  // A grey patch maps to those gains.
  const cv::Mat grey(8, 8, CV_32FC3, cv::Scalar::all(0.4));
  CameraEffects fx = plainCamera();
  fx.white_balance = g;
  const cv::Vec3f p = applyCameraEffects(grey, fx, 1).at<cv::Vec3f>(3, 4);
  EXPECT_NEAR(p[0], 0.4 * g.x(), 1e-6);
  EXPECT_NEAR(p[1], 0.4, 1e-6);
  EXPECT_NEAR(p[2], 0.4 * g.z(), 1e-6);
}

TEST(CameraEffects, SaturationScalesChromaAndKeepsLuminanceAndGrey) {
  cv::Mat img(2, 2, CV_32FC3, cv::Scalar::all(0.3));
  img.at<cv::Vec3f>(0, 0) = cv::Vec3f(0.2f, 0.4f, 0.6f);  // Y = 0.2126*0.2 + 0.7152*0.4 + 0.0722*0.6 = 0.37192
  CameraEffects fx = plainCamera();
  fx.saturation = 1.3f;
  const cv::Mat out = applyCameraEffects(img, fx, 1);
  const cv::Vec3f p = out.at<cv::Vec3f>(0, 0);
  EXPECT_NEAR(p[0], 0.37192 + 1.3 * (0.2 - 0.37192), 1e-5);
  EXPECT_NEAR(p[2], 0.37192 + 1.3 * (0.6 - 0.37192), 1e-5);
  EXPECT_NEAR(0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2], 0.37192, 1e-5);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(out.at<cv::Vec3f>(1, 1)[c], 0.3f, 1e-6);
}

TEST(CameraEffects, NoiseHasTheConfiguredStdAndKeepsTheMean) {
  CameraEffects fx = plainCamera();
  fx.shot_noise = 4e-4f;
  fx.read_noise = 0.003f;
  for (const double level : {0.25, 0.04}) {
    const cv::Mat img(300, 300, CV_32FC3, cv::Scalar::all(level));
    const cv::Mat out = applyCameraEffects(img, fx, 42);
    cv::Scalar mean, sd;
    cv::meanStdDev(out, mean, sd);
    const double expected = std::sqrt(4e-4 * level + 0.003 * 0.003);  // 0.01044 and 0.00500
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(sd[c], expected, 0.03 * expected) << level << " " << c;
      EXPECT_NEAR(mean[c], level, 4.0 * expected / 300.0) << level << " " << c;
    }
  }
}

TEST(CameraEffects, BlurKeepsAConstantImageAndSoftensAnEdge) {
  const cv::Mat k = blurKernel(0.7f, 1.3f);
  EXPECT_NEAR(cv::sum(k)[0], 1.0, 1e-6);
  for (int i = 0; i < k.cols / 2; ++i) EXPECT_NEAR(k.at<float>(0, i), k.at<float>(0, k.cols - 1 - i), 1e-7);
  EXPECT_EQ(blurKernel(0.0f, 0.0f).cols, 1);
  CameraEffects fx = plainCamera();
  fx.blur_sigma = 0.7f;
  fx.shake_x = 1.3f;
  fx.shake_y = 0.4f;
  const cv::Mat flat(40, 60, CV_32FC3, cv::Scalar::all(0.3));
  EXPECT_LT(cv::norm(applyCameraEffects(flat, fx, 1), flat, cv::NORM_INF), 1e-6);
  cv::Mat step(40, 60, CV_32FC3, cv::Scalar::all(0.1));
  step.colRange(30, 60).setTo(cv::Scalar::all(0.9));
  const cv::Mat out = applyCameraEffects(step, fx, 1);
  float max_step = 0;
  for (int u = 0; u + 1 < 60; ++u) max_step = std::max(max_step, std::abs(out.at<cv::Vec3f>(20, u + 1)[0] - out.at<cv::Vec3f>(20, u)[0]));
  EXPECT_LT(max_step, 0.5f * 0.8f);  // the 0.8 jump is spread over several pixels
  EXPECT_NEAR(cv::mean(out)[0], cv::mean(step)[0], 1e-4);
}

TEST(CameraEffects, ToneCurveIsGammaThenAnSCurve) {
  CameraEffects fx = plainCamera();
  cv::Mat img(1, 3, CV_32FC3);
  img.at<cv::Vec3f>(0, 0) = cv::Vec3f::all(static_cast<float>(std::pow(0.25, 2.2)));  // display 0.25
  img.at<cv::Vec3f>(0, 1) = cv::Vec3f::all(static_cast<float>(std::pow(0.6, 2.2)));   // display 0.6
  img.at<cv::Vec3f>(0, 2) = cv::Vec3f(2.0f, 0.0f, -1.0f);                             // clipped
  const cv::Mat plain = toneMap(img, fx);
  EXPECT_EQ(plain.at<cv::Vec3b>(0, 0)[1], 64);  // 255 * 0.25 = 63.75
  EXPECT_EQ(plain.at<cv::Vec3b>(0, 1)[1], 153);  // 255 * 0.6
  EXPECT_EQ(plain.at<cv::Vec3b>(0, 2), cv::Vec3b(0, 0, 255));  // BGR
  fx.contrast = 0.4f;
  const cv::Mat s = toneMap(img, fx);
  // S(y) = y + 0.4 (3y^2 - 2y^3 - y): S(0.25) = 0.2125 -> 54 (darker shadows),
  // S(0.6) = 0.6192 -> 158 (brighter light tones)
  EXPECT_EQ(s.at<cv::Vec3b>(0, 0)[0], 54);
  EXPECT_EQ(s.at<cv::Vec3b>(0, 1)[0], 158);
}

TEST(CameraEffects, SameSeedSameBytesAndDisabledIsTheIdentity) {
  const cv::Mat img = texturedImage();
  const CameraEffects a = sampleCameraEffects(CameraEffectsConfig{}, 7), b = sampleCameraEffects(CameraEffectsConfig{}, 7);
  const CameraEffects c = sampleCameraEffects(CameraEffectsConfig{}, 8);
  ASSERT_TRUE(a.enabled);
  EXPECT_EQ(a.exposure, b.exposure);
  EXPECT_NE(a.exposure, c.exposure);
  const cv::Mat x = developImage(img, effectsAtFrame(a, 3), 11), y = developImage(img, effectsAtFrame(b, 3), 11);
  EXPECT_EQ(cv::norm(x, y, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(x, developImage(img, effectsAtFrame(a, 3), 12), cv::NORM_L1), 0.0);  // noise seed
  EXPECT_GT(cv::norm(x, developImage(img, effectsAtFrame(c, 3), 11), cv::NORM_L1), 0.0);  // other camera
  // Disabled: linear identity, and the written image is the historical sensor model.
  EXPECT_EQ(cv::norm(applyCameraEffects(img, CameraEffects{}, 5), img, cv::NORM_INF), 0.0);
  CameraEffectsConfig off;
  off.enabled = false;
  const CameraEffects none = sampleCameraEffects(off, 7);
  EXPECT_FALSE(none.enabled);
  const SensorNoise legacy;
  EXPECT_EQ(cv::norm(cameraImage(img, none, 3, 9, legacy), toSensorImage(img, legacy, 9), cv::NORM_INF), 0.0);
}

TEST(CameraEffects, ExposureDriftsSmoothlyWithinItsAmplitude) {
  CameraEffectsConfig cfg;
  cfg.exposure_drift_ev = 0.1;
  const CameraEffects s = sampleCameraEffects(cfg, 3);
  double lo = 1e9, hi = 0, max_jump = 0, prev = 0;
  for (size_t f = 0; f < 200; ++f) {
    const CameraEffects fx = effectsAtFrame(s, f);
    const double ev = std::log2(fx.exposure / s.exposure);
    EXPECT_LE(std::abs(ev), 0.1 + 1e-6);
    EXPECT_GE(fx.shake_x, 0.0f);
    EXPECT_LE(fx.shake_x, cfg.shake_blur_max);
    lo = std::min(lo, ev);
    hi = std::max(hi, ev);
    if (f > 0) max_jump = std::max(max_jump, std::abs(ev - prev));
    prev = ev;
  }
  EXPECT_GT(hi - lo, 0.05);       // it does drift ...
  EXPECT_LT(max_jump, 0.2 * 0.1 * 3);  // ... smoothly (time scale 30 frames)
}

TEST(CameraEffects, ConfigReadsTheSceneSectionAndChecksRanges) {
  ConfigReader r = ConfigReader::fromString("scene:\n  camera_effects:\n    enabled: false\n    blur_sigma_max: 1.5\n"
                                            "  sky:\n    turbidity_max: 6\n");
  ScenarioConfig c;
  ConfigReader scene = r.section("scene");
  c.read(scene);
  r.finish();
  EXPECT_FALSE(c.camera_effects.enabled);
  EXPECT_DOUBLE_EQ(c.camera_effects.blur_sigma_max, 1.5);
  EXPECT_DOUBLE_EQ(c.sky.turbidity_max, 6.0);
  ConfigReader bad = ConfigReader::fromString("scene:\n  camera_effects:\n    vignetting_corner_min: 2\n", "cfg.yaml");
  ScenarioConfig d;
  ConfigReader bad_scene = bad.section("scene");
  try {
    d.read(bad_scene);
    FAIL() << "accepted an out-of-range value";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cfg.yaml:3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("vignetting_corner_min"), std::string::npos) << e.what();
  }
}

TEST(CameraEffects, WriterChangesOnlyTheImage) {
  ScenarioConfig sc;
  sc.frames = 2;
  sc.moving = 3;
  sc.parked = 4;
  Scene scene = generateScene(sc);
  ASSERT_TRUE(scene.camera_effects.enabled);
  SequenceOptions opt;
  opt.camera.width = 310;
  opt.camera.height = 94;
  opt.camera.noise_seed = 4;
  opt.lidar.azimuth_steps = 256;
  SceneRenderer renderer(scene);  // the camera is no part of the geometry: switch it in place
  const FrameOutputs a = renderFrame(renderer, 1, opt);
  scene.camera_effects.enabled = false;
  const FrameOutputs b = renderFrame(renderer, 1, opt);
  EXPECT_EQ(cv::norm(a.camera.moving_id, b.camera.moving_id, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.camera.semantic, b.camera.semantic, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.camera.linear_rgb, b.camera.linear_rgb, cv::NORM_INF), 0.0);
  ASSERT_EQ(a.scan.cloud.size(), b.scan.cloud.size());
  EXPECT_EQ(a.scan.cloud.label, b.scan.cloud.label);
  EXPECT_EQ(a.scan.range, b.scan.range);
  ASSERT_EQ(a.camera.bgr.size(), b.camera.bgr.size());
  EXPECT_GT(cv::norm(a.camera.bgr, b.camera.bgr, cv::NORM_L1) / static_cast<double>(a.camera.bgr.total()), 2.0);
}

}  // namespace
