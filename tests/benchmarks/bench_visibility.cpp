// Visibility check of the fused map (slam/map/visibility_check.hpp) on synthetic urban scans
// (riwslam synth's default scene, GT poses): storing a range image per scan, and clean() (OctoMap
// occupancy + the visibility test of every occupied non-ground map point) against the
// OctoMap-only cleaned map, with range images of the fused scans only (every 6 m) and of every
// second frame (~2 m).
//   ./build-vis/tests/bench_visibility
#include <riw/datasets/synth/generator.hpp>
#include <riw/datasets/synth/renderer.hpp>
#include <riw/slam/map/map_fusion.hpp>
#include <riw/slam/map/visibility_check.hpp>

#include <benchmark/benchmark.h>

#include <memory>

namespace {

using namespace riw;

constexpr size_t kFrames = 120;  // 120 m at the urban cruise speed of 10 m/s
constexpr size_t kFuseEvery = 6;

struct Scans {
  std::vector<PointCloud> velo;
  std::vector<SE3> pose;
};

const Scans& scans() {
  static const Scans s = [] {
    synth::ScenarioConfig c;
    c.frames = kFrames;
    c.seed = 21;
    const synth::Scene scene = synth::generateScene(c);
    synth::SceneRenderer renderer(scene);
    Scans out;
    for (size_t i = 0; i < kFrames; ++i) {
      out.velo.push_back(renderer.scanLidar(i).cloud);
      out.pose.push_back(scene.veloPose(i));
    }
    return out;
  }();
  return s;
}

/// Fuses every kFuseEvery-th scan; stores range images of every image_every-th other one.
std::unique_ptr<slam::MapFusion> fusedMap(size_t image_every) {
  const Scans& s = scans();
  auto fusion = std::make_unique<slam::MapFusion>();
  for (size_t i = 0; i < s.velo.size(); ++i) {
    if (i % kFuseEvery == 0)
      fusion->insert(s.velo[i], s.pose[i]);
    else if (image_every > 0 && i % image_every == 0)
      fusion->addVisibilityScan(s.velo[i], s.pose[i]);
  }
  return fusion;
}

void BM_StoreRangeImage(benchmark::State& state) {
  const Scans& s = scans();
  slam::VisibilityCheck check;
  size_t i = 0;
  for (auto _ : state) check.addScan(s.velo[i % s.velo.size()], s.pose[i % s.velo.size()]), ++i;
  state.counters["points"] = static_cast<double>(s.velo[0].size());
  state.counters["kB_per_image"] = static_cast<double>(check.memoryBytes()) / 1024.0 / static_cast<double>(check.numScans());
}
BENCHMARK(BM_StoreRangeImage)->Unit(benchmark::kMillisecond);

void BM_OctomapCleanedMap(benchmark::State& state) {
  const auto fusion = fusedMap(0);
  for (auto _ : state) benchmark::DoNotOptimize(fusion->octomapCleanedMap().xyz.data());
  state.counters["map_points"] = static_cast<double>(fusion->accumulatedMap().size());
}
BENCHMARK(BM_OctomapCleanedMap)->Unit(benchmark::kMillisecond);

/// Arg: range images of every Arg-th frame besides the fused ones (0 = fused scans only).
void BM_CleanWithVisibility(benchmark::State& state) {
  const auto fusion = fusedMap(static_cast<size_t>(state.range(0)));
  slam::MapCleaning c;
  for (auto _ : state) c = fusion->clean();
  state.counters["images"] = static_cast<double>(fusion->numVisibilityScans());
  state.counters["tested"] = static_cast<double>(c.visibility.tested);
  state.counters["projections"] = static_cast<double>(c.visibility.projections);
  state.counters["removed"] = static_cast<double>(c.visibility.removed);
  state.counters["check_ms"] = c.visibility.ms;
}
BENCHMARK(BM_CleanWithVisibility)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
