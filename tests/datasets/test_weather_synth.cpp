// The glue between the weather effects and the synthetic renderer (no rendering here: the
// buffers are built by hand; the end-to-end path is tested through `riwslam synth-dataset`).
#include <gtest/gtest.h>

#include <riw/datasets/synth/generator.hpp>
#include <riw/datasets/weather/synth_weather.hpp>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <limits>

namespace riw::weather {
namespace {

TEST(WeatherSynth, InputTakesRoadMaskFromMaterialsAndScalesIntrinsics) {
  synth::Scene scene;
  scene.calib = synth::kittiSequence00Calibration();
  scene.materials.resize(3);
  scene.materials[1].is_road = true;
  synth::CameraFrame f;
  const cv::Size size(scene.image_width, scene.image_height);
  f.linear_rgb = cv::Mat(size, CV_32FC3, cv::Scalar::all(0.2));
  f.range = cv::Mat(size, CV_32F, cv::Scalar(10));
  f.material = cv::Mat(size, CV_16U, cv::Scalar(0));
  f.material.rowRange(200, 376).setTo(cv::Scalar(1));
  f.material.row(0).setTo(cv::Scalar(synth::CameraFrame::kNoMaterial));
  const WeatherInput in = weatherInput(f, scene, 2);
  ASSERT_EQ(in.road_mask.type(), CV_8U);
  EXPECT_EQ(cv::countNonZero(in.road_mask), 176 * scene.image_width);
  EXPECT_EQ(in.road_mask.at<uint8_t>(199, 5), 0);
  EXPECT_EQ(in.road_mask.at<uint8_t>(200, 5), 255);
  EXPECT_NEAR(in.camera.fx, scene.calib.camera(2).fx, 1e-9);
  // Half resolution: intrinsics scaled like the renderer's.
  synth::CameraFrame half;
  half.linear_rgb = cv::Mat(size / 2, CV_32FC3, cv::Scalar::all(0.2));
  const WeatherInput h = weatherInput(half, scene, 2);
  EXPECT_NEAR(h.camera.fx, scene.calib.camera(2).fx * 620.0 / 1241.0, 1e-9);
  EXPECT_NEAR(h.camera.cy, (scene.calib.camera(2).cy + 0.5) * 188.0 / 376.0 - 0.5, 1e-9);
}

TEST(WeatherSynth, LightingPresetMapsOntoRendererLighting) {
  const LightingPreset p = IlluminationConfig::sunsetDefaults().light;
  const synth::Lighting l = toSynthLighting(p);
  EXPECT_NEAR(std::asin(l.sun_direction.z()) * 180 / M_PI, p.sun_elevation_deg, 1e-4);
  EXPECT_NEAR(std::atan2(l.sun_direction.y(), l.sun_direction.x()) * 180 / M_PI, p.sun_azimuth_deg - 360, 1e-4);
  EXPECT_FLOAT_EQ(l.sun_color.x(), static_cast<float>(p.sun_colour[0]));
  EXPECT_FLOAT_EQ(l.sky_horizon.z(), static_cast<float>(p.sky_horizon[2]));
  EXPECT_TRUE(l.shadows);
  EXPECT_EQ(l.road_wetness, 0.0f);
  EXPECT_EQ(l.exposure, 1.0f);
}

TEST(WeatherSynth, DegradedScanKeepsItsArraysConsistent) {
  synth::LidarScan scan;
  for (int i = 0; i < 4000; ++i) {
    const float r = 2.0f + 0.025f * i;  // 2 .. 102 m
    const float az = 0.0015f * i;
    scan.cloud.xyz.emplace_back(r * std::cos(az), r * std::sin(az), -1.0f);
    scan.cloud.intensity.push_back(0.4f);
    scan.cloud.label.push_back(makeLabel(40, 0));
    scan.ring.push_back(static_cast<uint16_t>(i % 64));
    scan.column.push_back(static_cast<uint16_t>(i / 64));
    scan.range.push_back(scan.cloud.xyz.back().norm());
    scan.true_range.push_back(scan.range.back());
    scan.incidence_cos.push_back(0.5f);
    scan.material.push_back(1);
  }
  LidarWeatherConfig cfg;
  cfg.fog_spurious_prob = 0.05;
  LidarWeatherStats st;
  const synth::LidarScan before = scan;
  degradeLidarScan(scan, Weather::kFog, cfg, 7, &st);
  const size_t n = scan.cloud.size();
  EXPECT_EQ(n, st.output);
  EXPECT_GT(st.lost, 0u);
  EXPECT_GT(st.spurious, 0u);
  for (const auto size : {scan.ring.size(), scan.column.size(), scan.range.size(), scan.true_range.size(),
                          scan.incidence_cos.size(), scan.material.size(), scan.cloud.label.size()})
    EXPECT_EQ(size, n);
  size_t spurious = 0;
  for (size_t i = 0; i < n; ++i) {
    EXPECT_NEAR(scan.range[i], scan.cloud.xyz[i].norm(), 1e-4);
    if (scan.cloud.label[i] == 0) {
      ++spurious;
      EXPECT_EQ(scan.material[i], synth::CameraFrame::kNoMaterial);
      EXPECT_LE(scan.range[i], cfg.spurious_range_max + 1e-4);
    } else {
      EXPECT_EQ(scan.material[i], 1);
      EXPECT_EQ(scan.incidence_cos[i], 0.5f);
    }
    if (i > 0) {
      EXPECT_GE(scan.column[i] * 64 + scan.ring[i], scan.column[i - 1] * 64 + scan.ring[i - 1]);  // order kept
    }
  }
  EXPECT_EQ(spurious, st.spurious);
  // Clear weather: untouched.
  synth::LidarScan same = before;
  degradeLidarScan(same, Weather::kClear, cfg, 7);
  EXPECT_EQ(same.cloud.size(), before.cloud.size());
  EXPECT_EQ(same.ring, before.ring);
}

TEST(WeatherSynth, RelightApproximationMatchesAnOvercastReRender) {
  // The fast path inverts the renderer's shading model: for ambient-only light (no shadows to
  // miss) it must agree with a real re-render up to the specular terms.
  synth::ScenarioConfig sc;
  sc.frames = 3;
  sc.moving = 2;
  sc.parked = 4;
  const synth::Scene scene = synth::generateScene(sc);
  synth::SceneRenderer renderer(scene);
  synth::CameraRenderOptions options;
  options.width = 310;
  options.height = 94;
  const synth::CameraFrame clear = renderer.renderCamera(1, toSynthLighting(clearPreset(scene)), options);
  const LightingPreset overcast = OvercastConfig::lightDefaults();
  const synth::CameraFrame truth = renderer.renderCamera(1, toSynthLighting(overcast), options);
  const WeatherInput in = weatherInput(clear, scene, options.camera);
  const cv::Mat approx = relightApproximate(in, clearPreset(scene), overcast);
  std::vector<double> rel;
  for (int y = 0; y < approx.rows; ++y)
    for (int x = 0; x < approx.cols; ++x) {
      const double a = luminance(approx.at<cv::Vec3f>(y, x)), t = luminance(truth.linear_rgb.at<cv::Vec3f>(y, x));
      if (t > 0.02) rel.push_back(std::abs(a - t) / t);
    }
  ASSERT_GT(rel.size(), approx.total() / 2);
  std::nth_element(rel.begin(), rel.begin() + rel.size() / 2, rel.end());
  EXPECT_LT(rel[rel.size() / 2], 0.03);  // median relative error
}

TEST(WeatherSynth, VariantsAreSeededAndChangeOnlyAppearance) {
  synth::ScenarioConfig sc;
  sc.frames = 3;
  const synth::Scene scene = synth::generateScene(sc);
  synth::SceneRenderer renderer(scene);
  synth::CameraRenderOptions options;
  options.width = 310;
  options.height = 94;
  const synth::CameraFrame clear = renderer.renderCamera(2, toSynthLighting(clearPreset(scene)), options);
  const auto stats = [](const cv::Mat& bgr) {
    cv::Mat grey;
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
    cv::Scalar mean, sd;
    cv::meanStdDev(grey, mean, sd);
    return std::pair<double, double>(mean[0], sd[0]);
  };
  const auto [clear_mean, clear_sd] = stats(clear.bgr);
  WeatherConfig rerender, fast;
  rerender.rerender = true;
  fast.rerender = false;
  for (Weather w : {Weather::kFog, Weather::kRain, Weather::kOvercast, Weather::kSunset, Weather::kMorning}) {
    const WeatherConfig& cfg = rerender;
    const cv::Mat a = renderWeatherVariant(renderer, 2, w, clear, cfg, options);
    const cv::Mat b = renderWeatherVariant(renderer, 2, w, clear, cfg, options);
    ASSERT_EQ(a.type(), CV_8UC3) << weatherName(w);
    ASSERT_EQ(a.size(), clear.bgr.size());
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << weatherName(w);
    EXPECT_GT(cv::norm(a, clear.bgr, cv::NORM_L1) / a.total(), 10.0) << weatherName(w);
    const auto [mean, sd] = stats(a);
    if (w == Weather::kFog || w == Weather::kOvercast) {
      EXPECT_LT(sd, 0.85 * clear_sd) << weatherName(w);
    }
    if (w == Weather::kRain) {
      EXPECT_LT(mean, clear_mean) << "rain is darker";
    }
  }
  // Low sun: long cast shadows (and more surfaces turned away) leave far fewer pixels sunlit
  // than under the clear render's high sun; the fast path cannot cast new shadows.
  const synth::CameraFrame low = renderer.renderCamera(2, toSynthLighting(IlluminationConfig::sunsetDefaults().light), options);
  EXPECT_LT(cv::countNonZero(low.sun_visible), 0.8 * cv::countNonZero(clear.sun_visible));
  const cv::Mat sunset_fast = renderWeatherVariant(renderer, 2, Weather::kSunset, clear, fast, options);
  EXPECT_GT(cv::norm(sunset_fast, clear.bgr, cv::NORM_L1) / sunset_fast.total(), 10.0);
  // The fast path and the re-render agree for ambient-only light.
  const cv::Mat slow = renderWeatherVariant(renderer, 2, Weather::kOvercast, clear, rerender, options);
  const cv::Mat quick = renderWeatherVariant(renderer, 2, Weather::kOvercast, clear, fast, options);
  EXPECT_LT(std::abs(stats(slow).first - stats(quick).first), 3.0);
}

}  // namespace
}  // namespace riw::weather
