// Dynamic-point removal and map fusion timings on real KITTI scans (kitti-mini 07):
//   DynamicFilter on one scan with a synthetic mask and with oracle masks from the labels,
//   MapFusion insert per keyframe at 0.2 m (GT poses), cleaned-map extraction (argument 1: the
//   local ground is a fitted plane, the default; 0: the window's minimum).
// Run: ./build/tests/bench_maps  (needs ../shared/data)
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/segmentation/oracle_segmenter.hpp>
#include <riw/slam/dynamic/dynamic_filter.hpp>
#include <riw/slam/dynamic/ground.hpp>
#include <riw/slam/map/map_fusion.hpp>
#include <riw/slam/map/map_ground_height.hpp>

#include <benchmark/benchmark.h>

#include <cstdio>
#include <memory>

#include "test_support.hpp"

namespace {

using namespace riw;

struct Data {
  KittiSequence seq;
  std::vector<Frame> frames;
  cv::Size size;
};

const Data* data() {
  static std::unique_ptr<Data> d = [] {
    std::unique_ptr<Data> out;
    if (!test::haveSharedData()) return out;
    KittiSequence seq = KittiSequence::open(test::sharedData("kitti-mini/sequences/07"));
    out = std::make_unique<Data>(Data{seq, {}, seq.imageSize()});
    for (size_t i = 0; i < seq.size(); ++i) out->frames.push_back(seq.load(i));
    return out;
  }();
  return d.get();
}

InstanceMasks syntheticMask(cv::Size size) {
  InstanceMasks m;
  m.ids = cv::Mat::zeros(size, CV_16UC1);
  m.ids(cv::Rect(size.width / 2 - 150, size.height / 2 - 40, 160, 110)).setTo(1);
  m.ids(cv::Rect(size.width / 8, size.height / 2 - 30, 220, 120)).setTo(2);  // near the left border
  m.scores = {{1, 0.9f}, {2, 0.8f}};
  return m;
}

void runFilter(benchmark::State& state, bool oracle) {
  const Data* d = data();
  if (!d) {
    state.SkipWithError("no ../shared/data");
    return;
  }
  const Frame& f = d->frames[0];
  const InstanceMasks masks =
      oracle ? masksFromLabels(f.scan, d->seq.calibration(), d->size, 6) : syntheticMask(d->size);
  const slam::DynamicFilter filter(slam::DynamicFilterConfig{}, d->seq.calibration(), d->size);
  slam::DynamicFilterResult r;
  double mask_ms = 0, ground_ms = 0, cluster_ms = 0;
  for (auto _ : state) {
    r = filter.filter(f.scan, masks);
    benchmark::DoNotOptimize(r.kept.xyz.data());
    mask_ms += r.mask_ms, ground_ms += r.ground_ms, cluster_ms += r.cluster_ms;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["points"] = static_cast<double>(f.scan.size());
  state.counters["mask_removed"] = static_cast<double>(r.counts.mask_removed);
  state.counters["cluster_removed"] = static_cast<double>(r.counts.cluster_removed);
  state.counters["mask_ms"] = mask_ms / n;
  state.counters["ground_ms"] = ground_ms / n;
  state.counters["cluster_ms"] = cluster_ms / n;
}

void BM_DynamicFilter_SyntheticMask(benchmark::State& state) { runFilter(state, false); }
void BM_DynamicFilter_OracleMask(benchmark::State& state) { runFilter(state, true); }
BENCHMARK(BM_DynamicFilter_SyntheticMask)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DynamicFilter_OracleMask)->Unit(benchmark::kMillisecond);

void BM_GroundClassification(benchmark::State& state) {
  const Data* d = data();
  if (!d) {
    state.SkipWithError("no ../shared/data");
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(slam::classifyGround(d->frames[0].scan, slam::GroundConfig{}).data());
}
BENCHMARK(BM_GroundClassification)->Unit(benchmark::kMillisecond);

// One keyframe insert into a map that already holds the previous keyframes (frames cycle 0..9).
// Argument: ray_voxel in decimetres (0 = one ray per occupied 0.2 m leaf; 10 = the pipeline's).
// Poses in the first frame's velodyne world (z up), as the pipeline's.
void BM_MapFusion_InsertKeyframe(benchmark::State& state) {
  const Data* d = data();
  if (!d) {
    state.SkipWithError("no ../shared/data");
    return;
  }
  slam::MapFusionConfig config;
  config.resolution = 0.2;
  config.ray_voxel = 0.1 * static_cast<double>(state.range(0));
  slam::MapFusion fusion(config);
  const SE3& Tr = d->seq.calibration().T_cam0_velo;
  size_t k = 0, rays = 0;
  for (auto _ : state) {
    const Frame& f = d->frames[k % d->frames.size()];
    const slam::FusionInsertStats s = fusion.insert(f.scan, Tr.inverse() * d->seq.groundTruth()[f.index] * Tr);
    rays += s.rays;
    ++k;
  }
  state.counters["rays_per_scan"] = static_cast<double>(rays) / static_cast<double>(state.iterations());
  state.counters["points_per_scan"] = static_cast<double>(d->frames[0].scan.size());
}
BENCHMARK(BM_MapFusion_InsertKeyframe)->Arg(0)->Arg(4)->Arg(10)->Unit(benchmark::kMillisecond)->Iterations(10);

/// A map of all ten scans at their ground-truth poses, or nullptr (benchmark skipped) without data.
std::unique_ptr<slam::MapFusion> fusedMap(benchmark::State& state, const slam::MapFusionConfig& config) {
  const Data* d = data();
  if (!d) {
    state.SkipWithError("no ../shared/data");
    return nullptr;
  }
  auto fusion = std::make_unique<slam::MapFusion>(config);
  const SE3& Tr = d->seq.calibration().T_cam0_velo;
  for (const Frame& f : d->frames) fusion->insert(f.scan, Tr.inverse() * d->seq.groundTruth()[f.index] * Tr);
  return fusion;
}

void BM_MapFusion_CleanedMap(benchmark::State& state) {
  slam::MapFusionConfig config;
  config.visibility.ground_plane = state.range(0) != 0;
  const std::unique_ptr<slam::MapFusion> fusion = fusedMap(state, config);
  if (!fusion) return;
  size_t n = 0;
  for (auto _ : state) n = fusion->cleanedMap().size();
  state.counters["map_points"] = static_cast<double>(n);
}
BENCHMARK(BM_MapFusion_CleanedMap)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->Iterations(3);

// The local ground of the accumulated 10-scan map alone (argument as above).
void BM_MapGroundHeight(benchmark::State& state) {
  const std::unique_ptr<slam::MapFusion> fusion = fusedMap(state, {});
  if (!fusion) return;
  const PointCloud map = fusion->accumulatedMap();
  slam::GroundPlaneParams params;
  params.fit_plane = state.range(0) != 0;
  for (auto _ : state) benchmark::DoNotOptimize(slam::MapGroundHeight(map.xyz, 0.5, 2, params).heightAbove(map.xyz[0]));
  state.counters["map_points"] = static_cast<double>(map.size());
}
BENCHMARK(BM_MapGroundHeight)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->Iterations(5);

}  // namespace

BENCHMARK_MAIN();
