// The LiDAR motion test per keyframe on real scans (kitti-mini 01, frame 4 with frames 3 and 5,
// ground-truth poses), on one core: ground classification, two range images, clustering.
// Goal (issue 13): <= 25 ms per keyframe. Run: ./build/tests/bench_lidar_motion (needs ../shared/data)
#include <riw/datasets/kitti_io.hpp>
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/lidar_motion/scan_motion.hpp>

#include <benchmark/benchmark.h>

#include <memory>

#include "test_support.hpp"

namespace {

using namespace riw;

struct Frames {
  PointCloud previous, scan, next;
  SE3 T_prev_t, T_next_t;
};

const Frames* frames() {
  static std::unique_ptr<Frames> f = [] {
    std::unique_ptr<Frames> out;
    if (!test::haveSharedData()) return out;
    const KittiSequence seq = KittiSequence::open(test::sharedData("kitti-mini/sequences/01"));
    const std::vector<SE3> cam0 = kitti::readPoses(test::sharedData("kitti-gt-poses/poses/01.txt"));
    const SE3 Tr = seq.calibration().T_cam0_velo;
    auto velo = [&](size_t i) { return Tr.inverse() * cam0.at(i) * Tr; };
    out = std::make_unique<Frames>();
    out->previous = seq.load(3).scan;
    out->scan = seq.load(4).scan;
    out->next = seq.load(5).scan;
    out->T_prev_t = velo(3).inverse() * velo(4);
    out->T_next_t = velo(5).inverse() * velo(4);
    return out;
  }();
  return f.get();
}

void BM_LidarMotion_Keyframe(benchmark::State& state) {
  const Frames* f = frames();
  if (!f) {
    state.SkipWithError("no ../shared/data");
    return;
  }
  const std::vector<lidar_motion::NeighbourScan> neighbours = {{&f->previous, f->T_prev_t}, {&f->next, f->T_next_t}};
  size_t clusters = 0;
  for (auto _ : state) clusters = lidar_motion::detectMovingClusters(f->scan, neighbours, {}).clusters.size();
  state.counters["clusters"] = static_cast<double>(clusters);
  state.counters["points"] = static_cast<double>(f->scan.size());
}
BENCHMARK(BM_LidarMotion_Keyframe)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
