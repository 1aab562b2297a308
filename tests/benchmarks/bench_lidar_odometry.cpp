// Time per frame of the LiDAR odometry + mapping (riw::slam::lidar::LidarOdometry) on the real
// HDL-64 scans of kitti-mini 01 (highway) and 07 (urban), ~120k points each: every benchmark
// iteration runs all 10 frames with a fresh odometry, so the mean includes the first frames'
// coarse-to-fine initialisation. Counters: ms_per_frame (mean over all frames), ms_steady
// (frames 2..9, with a motion prior), cpu_ms_per_frame (process CPU time, all threads),
// thread_cpu_ms[_steady] (CPU time of the calling thread: the wall time on 2 idle cores, see
// threadCpuMs) and the mean wall ms of each stage. On a loaded machine the wall figures grow
// with the load; the CPU figures do not.
// Run (2 cores): taskset -c 0,1 ./build/tests/bench_lidar_odometry
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/slam/lidar/lidar_odometry.hpp>

#include <benchmark/benchmark.h>

#include <time.h>

#include <ctime>
#include <map>
#include <memory>

#include "test_support.hpp"

namespace {

using namespace riw;
namespace lidar = riw::slam::lidar;

const std::vector<PointCloud>& scans(const std::string& name) {
  static std::map<std::string, std::unique_ptr<std::vector<PointCloud>>> cache;
  auto& slot = cache[name];
  if (!slot) {
    slot = std::make_unique<std::vector<PointCloud>>();
    const KittiSequence s = KittiSequence::open(test::sharedData("kitti-mini/sequences/" + name));
    FrameContent what;
    what.labels = false;
    for (size_t i = 0; i < s.size(); ++i) slot->push_back(s.load(i, what).scan);
  }
  return *slot;
}

/// CPU time of the calling thread (ms). The odometry's serial work all runs on the calling
/// thread, which also takes part in every parallel section, so on 2 otherwise idle cores the
/// wall time per frame is close to this even when the benchmark machine is shared.
double threadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

const char* seqName(int64_t arg) { return arg == 1 ? "01" : "07"; }

void BM_LidarOdometry(benchmark::State& state) {
  if (!test::haveSharedData()) {
    state.SkipWithError("no ../shared/data");
    return;
  }
  const auto& frames = scans(seqName(state.range(0)));
  std::map<std::string, double> stage_ms;
  std::vector<std::string> stage_order;
  double total_ms = 0, steady_ms = 0, points = 0, thread_ms = 0, thread_steady_ms = 0;
  size_t n = 0, n_steady = 0;
  const std::clock_t cpu_start = std::clock();
  for (auto _ : state) {
    lidar::LidarOdometry odometry;
    for (size_t i = 0; i < frames.size(); ++i) {
      const double cpu0 = threadCpuMs();
      const lidar::LidarFrameResult r = odometry.process(frames[i]);
      const double cpu = threadCpuMs() - cpu0;
      thread_ms += cpu;
      if (i >= 2) thread_steady_ms += cpu;
      for (const auto& [stage, ms] : r.timings_ms) {
        if (!stage_ms.count(stage)) stage_order.push_back(stage);
        stage_ms[stage] += ms;
        if (stage == "total") {
          total_ms += ms;
          if (i >= 2) steady_ms += ms, ++n_steady;
        }
      }
      points += static_cast<double>(frames[i].size());
      ++n;
    }
  }
  // Process CPU time of all threads: wall time on 2 free cores is at least half of it.
  state.counters["cpu_ms_per_frame"] = 1e3 * static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC / n;
  state.counters["ms_per_frame"] = total_ms / n;
  state.counters["thread_cpu_ms"] = thread_ms / n;
  state.counters["thread_cpu_ms_steady"] = n_steady ? thread_steady_ms / n_steady : 0.0;
  state.counters["ms_steady"] = n_steady ? steady_ms / n_steady : 0.0;
  state.counters["points"] = points / n;
  for (const auto& stage : stage_order)
    if (stage != "total") state.counters[stage + "_ms"] = stage_ms[stage] / n;
}
BENCHMARK(BM_LidarOdometry)->Arg(1)->Arg(7)->Unit(benchmark::kMillisecond)->MinTime(3.0);

}  // namespace

BENCHMARK_MAIN();
