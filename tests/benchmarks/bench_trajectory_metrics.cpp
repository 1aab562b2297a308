// Runtime of the trajectory evaluator on the longest real KITTI ground truth (00: 4541 poses,
// 3.7 km) against a perturbed copy. Run: ./build/tests/bench_trajectory_metrics
#include <riw/datasets/kitti_io.hpp>
#include <riw/slam/trajectory_metrics.hpp>

#include <benchmark/benchmark.h>

#include "test_support.hpp"

namespace {

using riw::slam::Trajectory;

struct Sequence00 {
  Trajectory gt, est;
  Sequence00() {
    gt = riw::kitti::readPoses(riw::test::sharedData("kitti-gt-poses/poses/00.txt"));
    // Integrated yaw-rate bias of 0.01 deg per frame.
    const riw::SE3 bias(riw::so3Exp(Eigen::Vector3d(0, 0.01 * M_PI / 180, 0)), Eigen::Vector3d::Zero());
    est.push_back(gt.front());
    for (size_t i = 1; i < gt.size(); ++i) est.push_back(est.back() * (gt[i - 1].inverse() * gt[i]) * bias);
  }
};
const Sequence00& data() {
  static const Sequence00 d;
  return d;
}

void BM_KittiDevkitMetric(benchmark::State& state) {
  const auto& d = data();
  for (auto _ : state) benchmark::DoNotOptimize(riw::slam::kittiOdometryMetric(d.gt, d.est));
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(d.gt.size()));
}
BENCHMARK(BM_KittiDevkitMetric)->Unit(benchmark::kMillisecond);

void BM_EvaluateTrajectoryAll(benchmark::State& state) {
  const auto& d = data();
  riw::slam::TrajectoryEvalConfig config;
  config.with_sim3 = true;
  for (auto _ : state) benchmark::DoNotOptimize(riw::slam::evaluateTrajectory(d.gt, d.est, config));
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(d.gt.size()));
}
BENCHMARK(BM_EvaluateTrajectoryAll)->Unit(benchmark::kMillisecond);

void BM_ReadPoses00(benchmark::State& state) {
  const std::string path = riw::test::sharedData("kitti-gt-poses/poses/00.txt");
  for (auto _ : state) benchmark::DoNotOptimize(riw::kitti::readPoses(path));
}
BENCHMARK(BM_ReadPoses00)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
