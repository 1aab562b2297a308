// Synthetic world throughput: scene generation, LiDAR scan, camera render, and a full frame
// (LiDAR + image_2 + labels + moving mask, encoded and written) of the default urban scene.
// Goal: >= 5 frames/s on 2 cores and <= 2 GB peak memory (the max_rss_mb counter).
//   ./build/tests/bench_synth --benchmark_min_time=3
#include <benchmark/benchmark.h>
#include <riw/core/atomic_file.hpp>
#include <riw/datasets/kitti_io.hpp>
#include <riw/datasets/synth/generator.hpp>
#include <riw/datasets/synth/sequence_writer.hpp>
#include <sys/resource.h>

#include <cmath>
#include <memory>
#include <vector>

#include "test_support.hpp"

namespace {

using namespace riw::synth;

double maxRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

/// User + system CPU seconds of the whole process (all threads). On a loaded machine the
/// wall time is inflated; the CPU time per frame / 2 is the 2-core wall time it implies.
double processCpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
void cpuCounters(benchmark::State& state, double cpu0) {
  const double per_frame = (processCpuSeconds() - cpu0) / static_cast<double>(state.iterations());
  state.counters["cpu_ms_per_frame"] = 1e3 * per_frame;
  state.counters["fps_2cores_from_cpu"] = 2.0 / per_frame;
}

ScenarioConfig urban() {
  ScenarioConfig c;
  c.frames = 200;
  c.seed = 7;
  return c;
}

struct World {
  Scene scene = generateScene(urban());
  std::unique_ptr<SceneRenderer> renderer = std::make_unique<SceneRenderer>(scene);
};
World& world() {
  static World w;
  return w;
}

void BM_GenerateScene(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(generateScene(urban()).objects.size());
  state.counters["max_rss_mb"] = maxRssMb();
}
BENCHMARK(BM_GenerateScene)->Unit(benchmark::kMillisecond);

void BM_BuildBvh(benchmark::State& state) {
  const Scene& s = world().scene;
  for (auto _ : state) SceneRenderer r(s);
}
BENCHMARK(BM_BuildBvh)->Unit(benchmark::kMillisecond);

void BM_LidarScan(benchmark::State& state) {
  World& w = world();
  size_t i = 0, points = 0;
  const double cpu0 = processCpuSeconds();
  for (auto _ : state) points += w.renderer->scanLidar(i++ % w.scene.frames).cloud.size();
  state.counters["points"] = static_cast<double>(points) / static_cast<double>(state.iterations());
  cpuCounters(state, cpu0);
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LidarScan)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_CameraRender(benchmark::State& state) {
  World& w = world();
  const Lighting light = Lighting::fromSun(w.scene.sun.elevation_deg, w.scene.sun.azimuth_deg);
  size_t i = 0;
  CameraRenderOptions opt;
  opt.noise_seed = 7;
  const double cpu0 = processCpuSeconds();
  for (auto _ : state) benchmark::DoNotOptimize(w.renderer->renderCamera(i++ % w.scene.frames, light, opt).bgr.data);
  cpuCounters(state, cpu0);
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CameraRender)->Unit(benchmark::kMillisecond)->UseRealTime();

/// The last stage of an image alone: the scene's camera effects (blur, noise, white balance,
/// tone curve, chroma softness) on a rendered frame, against the plain gamma + 8-bit noise.
void BM_CameraEffects(benchmark::State& state) {
  World& w = world();
  const CameraFrame f = w.renderer->renderCamera(5, Lighting::fromDaylight(w.scene.sun));
  const bool effects = state.range(0) != 0;
  CameraEffects fx = w.scene.camera_effects;
  fx.enabled = effects;
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(cameraImage(f.linear_rgb, fx, i++, 7, SensorNoise{}).data);
  state.SetLabel(effects ? "camera effects" : "toSensorImage");
}
BENCHMARK(BM_CameraEffects)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();

/// The sky model per escaping ray (gradient, glow, sun disc; clouds with Arg = cover %), over
/// the view directions of image_2's upper half.
void BM_SkyRadiance(benchmark::State& state) {
  DaylightParams p;
  p.cloud_cover = static_cast<double>(state.range(0)) / 100.0;
  p.cloud_seed = 3;
  const Lighting l = Lighting::fromDaylight(makeDaylight(p));
  std::vector<Eigen::Vector3f> dirs;
  for (int v = 0; v < 64; ++v)
    for (int u = 0; u < 256; ++u)
      dirs.push_back(Eigen::Vector3f(std::cos(u * 0.005f), std::sin(u * 0.005f), 0.005f + 0.004f * static_cast<float>(v)).normalized());
  for (auto _ : state)
    for (const Eigen::Vector3f& d : dirs) benchmark::DoNotOptimize(skyRadiance(l, d));
  state.counters["ns_per_ray"] = benchmark::Counter(static_cast<double>(state.iterations() * dirs.size()),
                                                    benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_SkyRadiance)->Arg(0)->Arg(50)->Unit(benchmark::kMillisecond);

/// What `riwslam synth` does per frame: render both sensors, encode and write the velodyne
/// scan, labels, image_2 and moving mask.
void BM_FullFrame(benchmark::State& state) {
  World& w = world();
  riw::test::TempDir dir;
  SequenceOptions opt;
  opt.camera.noise_seed = 7;
  size_t i = 0;
  const double cpu0 = processCpuSeconds();
  for (auto _ : state) {
    const size_t f = i++ % w.scene.frames;
    FrameOutputs out = renderFrame(*w.renderer, f, opt);
    const std::string name = riw::kitti::frameName(f);
    riw::kitti::writeVelodyne(dir.file(name + ".bin"), out.scan.cloud);
    riw::kitti::writeLabels(dir.file(name + ".label"), out.scan.cloud.label);
    riw::writeImageAtomic(dir.file(name + ".png"), out.camera.bgr);
    riw::writeImageAtomic(dir.file(name + "_mask.png"), out.camera.moving_id);
  }
  cpuCounters(state, cpu0);
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["max_rss_mb"] = maxRssMb();
}
BENCHMARK(BM_FullFrame)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
