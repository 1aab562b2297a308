// Cost per 1241x376 frame of each weather post-effect (goal <= 0.1 s per variant) and of the
// LiDAR degradation on an HDL-64-sized scan. Run: ./build/tests/bench_weather
#include <benchmark/benchmark.h>

#include <riw/datasets/synth/generator.hpp>
#include <riw/datasets/weather/camera_weather.hpp>
#include <riw/datasets/weather/lidar_weather.hpp>
#include <riw/datasets/weather/synth_weather.hpp>

#include <memory>

#include <cmath>
#include <limits>

namespace {

using namespace riw::weather;

/// KITTI-sized view (P2 intrinsics) of a textured road scene: road below the horizon
/// (ground-plane range), facades 30 m away above it, sky in the top rows.
WeatherInput kittiScene() {
  const cv::Size size(1241, 376);
  WeatherInput in;
  in.camera.fx = in.camera.fy = 718.856;
  in.camera.cx = 607.1928;
  in.camera.cy = 185.2157;
  Eigen::Matrix3d R;
  R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  in.T_world_cam = riw::SE3(R, Eigen::Vector3d(0, 0, 1.65));
  in.linear_rgb = cv::Mat(size, CV_32FC3);
  cv::RNG rng(3);
  rng.fill(in.linear_rgb, cv::RNG::UNIFORM, cv::Scalar::all(0.05), cv::Scalar::all(0.7));
  in.range = cv::Mat(size, CV_32F, cv::Scalar(30.0f));
  in.road_mask = cv::Mat::zeros(size, CV_8U);
  in.normal = cv::Mat(size, CV_32FC3, cv::Scalar(0, 0, 1));
  for (int y = 0; y < size.height; ++y) {
    const double down = (y - in.camera.cy) / in.camera.fy;
    for (int x = 0; x < size.width; ++x) {
      if (y < 40) in.range.at<float>(y, x) = std::numeric_limits<float>::infinity();
      if (down > 0.055) {  // road nearer than the facades
        in.range.at<float>(y, x) = static_cast<float>(1.65 / down);
        in.road_mask.at<uint8_t>(y, x) = 255;
      }
    }
  }
  return in;
}

const WeatherInput& scene() {
  static const WeatherInput in = kittiScene();
  return in;
}

void BM_Variant(benchmark::State& state, Weather w) {
  const WeatherConfig cfg;
  uint64_t seed = 0;
  for (auto _ : state) benchmark::DoNotOptimize(applyWeather(w, scene(), cfg, ++seed));
  state.SetLabel("1241x376");
}
BENCHMARK_CAPTURE(BM_Variant, fog, Weather::kFog)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Variant, rain, Weather::kRain)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Variant, sunset, Weather::kSunset)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Variant, morning, Weather::kMorning)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Variant, overcast, Weather::kOvercast)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RelightApproximate(benchmark::State& state) {  // the fast path (rerender = false)
  WeatherInput in = scene();
  const LightingPreset day, sunset = IlluminationConfig::sunsetDefaults().light;
  for (auto _ : state) benchmark::DoNotOptimize(relightApproximate(in, day, sunset));
}
BENCHMARK(BM_RelightApproximate)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RainWithDrops(benchmark::State& state) {
  WeatherConfig cfg;
  cfg.rain.drops = 20;
  uint64_t seed = 0;
  for (auto _ : state) benchmark::DoNotOptimize(applyRain(scene(), cfg.rain, ++seed));
}
BENCHMARK(BM_RainWithDrops)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_LidarFog(benchmark::State& state) {
  riw::PointCloud scan;  // 64 x 2083 beams, ranges 2..100 m
  for (int b = 0; b < 64; ++b)
    for (int a = 0; a < 2083; ++a) {
      const double az = 2 * M_PI * a / 2083, el = (2.0 - 0.42 * b) * M_PI / 180, r = 2.0 + (a * 7 + b * 13) % 98;
      scan.xyz.emplace_back(r * std::cos(el) * std::cos(az), r * std::cos(el) * std::sin(az), r * std::sin(el));
      scan.intensity.push_back(0.3f);
      scan.label.push_back(40);
    }
  const LidarWeatherConfig cfg;
  uint64_t seed = 0;
  for (auto _ : state) benchmark::DoNotOptimize(applyLidarWeather(scan, Weather::kFog, cfg, ++seed));
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(scan.size()));
}
BENCHMARK(BM_LidarFog)->Unit(benchmark::kMillisecond)->UseRealTime();

/// End to end on the synthetic world: what one extra variant of one frame costs in
/// `riwslam synth` (re-render with the variant's light where needed + effect + tone/noise).
struct SynthFrame {
  riw::synth::Scene scene;
  std::unique_ptr<riw::synth::SceneRenderer> renderer;
  riw::synth::CameraFrame clear;
  riw::synth::CameraRenderOptions options;
};
SynthFrame& synthFrame() {
  static SynthFrame f = [] {
    SynthFrame s;
    riw::synth::ScenarioConfig c;
    c.frames = 20;
    s.scene = riw::synth::generateScene(c);
    s.renderer = std::make_unique<riw::synth::SceneRenderer>(s.scene);
    s.clear = s.renderer->renderCamera(10, riw::synth::Lighting::fromSun(s.scene.sun.elevation_deg, s.scene.sun.azimuth_deg),
                                       s.options);
    return s;
  }();
  return f;
}

void BM_SynthVariant(benchmark::State& state, Weather w) {
  SynthFrame& f = synthFrame();
  const WeatherConfig cfg;
  for (auto _ : state)
    benchmark::DoNotOptimize(renderWeatherVariant(*f.renderer, 10, w, f.clear, cfg, f.options));
  state.SetLabel("urban 1241x376, incl. re-render");
}
BENCHMARK_CAPTURE(BM_SynthVariant, fog, Weather::kFog)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SynthVariant, rain, Weather::kRain)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SynthVariant, sunset, Weather::kSunset)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SynthVariant, morning, Weather::kMorning)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SynthVariant, overcast, Weather::kOvercast)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SynthVariantFast(benchmark::State& state, Weather w) {  // WeatherConfig::rerender = false
  SynthFrame& f = synthFrame();
  WeatherConfig cfg;
  cfg.rerender = false;
  for (auto _ : state)
    benchmark::DoNotOptimize(renderWeatherVariant(*f.renderer, 10, w, f.clear, cfg, f.options));
  state.SetLabel("urban 1241x376, relit");
}
BENCHMARK_CAPTURE(BM_SynthVariantFast, rain, Weather::kRain)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SynthVariantFast, sunset, Weather::kSunset)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_SynthVariantFast, overcast, Weather::kOvercast)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SynthClearRender(benchmark::State& state) {  // reference: the clear image_2 render
  SynthFrame& f = synthFrame();
  const auto light = riw::synth::Lighting::fromSun(f.scene.sun.elevation_deg, f.scene.sun.azimuth_deg);
  for (auto _ : state) benchmark::DoNotOptimize(f.renderer->renderCamera(10, light, f.options));
}
BENCHMARK(BM_SynthClearRender)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
