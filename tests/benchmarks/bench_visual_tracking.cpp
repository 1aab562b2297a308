// Time per frame of the direct visual tracker on real KITTI images (kitti-mini 01: 1241x376,
// 07: 1226x370): image pyramid, keyframe creation (depth projection + point selection), frame-
// to-keyframe tracking, and the sliding-window refinement. Single-threaded.
// Run: ./build/tests/bench_visual_tracking
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/slam/visual/direct_tracker.hpp>

#include <benchmark/benchmark.h>

#include <map>
#include <memory>

#include "test_support.hpp"

namespace {

using namespace riw;
using namespace riw::visual;

struct Sequence {
  KittiCalibration calib;
  std::vector<Frame> frames;
  std::vector<SE3> T_world_cam2;
  cv::Size size;
};

const Sequence& sequence(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Sequence>> cache;
  auto& slot = cache[name];
  if (!slot) {
    slot = std::make_unique<Sequence>();
    const KittiSequence s = KittiSequence::open(test::sharedData("kitti-mini/sequences/" + name));
    slot->calib = s.calibration();
    FrameContent what;
    what.image = true;
    what.labels = false;
    for (size_t i = 0; i < s.size(); ++i) {
      slot->frames.push_back(s.load(i, what));
      slot->T_world_cam2.push_back(s.groundTruth()[i] * slot->calib.T_cam_cam0(2).inverse());
    }
    slot->size = slot->frames[0].image.size();
  }
  return *slot;
}

const char* seqName(int64_t arg) { return arg == 1 ? "01" : "07"; }

void BM_ImagePyramid(benchmark::State& state) {
  const Sequence& s = sequence(seqName(state.range(0)));
  ImagePyramid pyramid;  // rebuilt in place, as the tracker does per frame
  for (auto _ : state) {
    pyramid.assign(s.frames[1].image, static_cast<int>(state.range(1)));
    benchmark::DoNotOptimize(pyramid.level(0).data);
  }
}
BENCHMARK(BM_ImagePyramid)->Args({1, 5})->Args({7, 5})->Unit(benchmark::kMillisecond);

void BM_SetKeyframe(benchmark::State& state) {
  const Sequence& s = sequence(seqName(state.range(0)));
  DirectTracker tracker = DirectTracker::forKitti(s.calib, s.size);
  size_t points = 0;
  for (auto _ : state) points = tracker.setKeyframe(s.frames[0].image, s.frames[0].scan).points.size();
  state.counters["points"] = static_cast<double>(points);
}
BENCHMARK(BM_SetKeyframe)->Arg(1)->Arg(7)->Unit(benchmark::kMillisecond);

// Frame i+1 against keyframe i for all 9 pairs in turn, from the previous pair's true motion
// (what the constant-velocity model predicts); the time includes the current frame's pyramid.
void BM_TrackFrame(benchmark::State& state) {
  const Sequence& s = sequence(seqName(state.range(0)));
  std::vector<DirectTracker> trackers;
  std::vector<SE3> guesses;
  for (size_t i = 0; i + 1 < s.frames.size(); ++i) {
    trackers.push_back(DirectTracker::forKitti(s.calib, s.size));
    trackers.back().setKeyframe(s.frames[i].image, s.frames[i].scan, {}, s.T_world_cam2[i]);
    const size_t a = i > 0 ? i - 1 : 0, b = i > 0 ? i : 1;
    guesses.push_back(s.T_world_cam2[b].inverse() * s.T_world_cam2[a]);
  }
  size_t k = 0;
  double iterations = 0, inliers = 0;
  for (auto _ : state) {
    const size_t i = k++ % trackers.size();
    const TrackingResult r = trackers[i].track(s.frames[i + 1].image, guesses[i]);
    iterations += r.iterations;
    inliers += static_cast<double>(r.stats.inliers);
  }
  state.counters["iterations"] = iterations / static_cast<double>(k);
  state.counters["inliers"] = inliers / static_cast<double>(k);
}
BENCHMARK(BM_TrackFrame)->Arg(1)->Arg(7)->Unit(benchmark::kMillisecond);

// One linearisation (residuals, weights, normal equations) of all keyframe points at level 0.
void BM_LinearizeLevel0(benchmark::State& state) {
  const Sequence& s = sequence(seqName(state.range(0)));
  DirectTracker tracker = DirectTracker::forKitti(s.calib, s.size);
  const Keyframe& kf = tracker.setKeyframe(s.frames[0].image, s.frames[0].scan);
  const ImagePyramid cur(s.frames[1].image, 1);
  const SE3 T = s.T_world_cam2[1].inverse() * s.T_world_cam2[0];
  ResidualWeighting w;
  w.cutoff = 30.0;
  size_t residuals = 0;
  for (auto _ : state) {
    const NormalEquations ne = accumulateNormalEquations(cur, tracker.camera(), 0, kf.points, T, {}, w, 0.1, 6);
    residuals = ne.stats.residuals + ne.outlier_residuals;
    benchmark::DoNotOptimize(ne.H(0, 0));
  }
  state.counters["residuals"] = static_cast<double>(residuals);
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(residuals));
}
BENCHMARK(BM_LinearizeLevel0)->Arg(1)->Arg(7)->Unit(benchmark::kMicrosecond);

// Window of 3 keyframes (frames 3, 5, 7 with true poses), current frame 8 already tracked.
void BM_WindowRefinement(benchmark::State& state) {
  const Sequence& s = sequence(seqName(state.range(0)));
  DirectTracker tracker = DirectTracker::forKitti(s.calib, s.size);
  for (size_t i : {3, 5, 7}) tracker.setKeyframe(s.frames[i].image, s.frames[i].scan, {}, s.T_world_cam2[i]);
  const TrackingResult r = tracker.track(s.frames[8].image, s.T_world_cam2[8].inverse() * s.T_world_cam2[7]);
  for (auto _ : state) benchmark::DoNotOptimize(tracker.refineWithWindow(r.T_world_cur));
}
BENCHMARK(BM_WindowRefinement)->Arg(1)->Arg(7)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
