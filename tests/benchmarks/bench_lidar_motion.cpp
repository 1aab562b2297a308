// The LiDAR motion test per keyframe on real scans (kitti-mini 01, frame 4 with frames 3 and 5,
// ground-truth poses), on one core: ground classification, two range images, clustering
// (BM_LidarMotion_Keyframe); the whole `lidar-motion` segmenter from constant-velocity
// predictions, each refined by projective ICP in the neighbour's range image
// (refine_poses=always), plus the image masks (BM_LidarMotionSegmenter_Keyframe, no earlier
// keyframes); frame 8 after frames 0-7, so with its three far neighbours (frames 5, 2, 0) at
// ground-truth world poses, each refined too, the kept scans' images reused
// (..._WithFarNeighbours/shift:1/refine:1/far:3/every:1, the steady state of a sequence; the
// other arguments take the shift test, the ICP or far neighbours away, or space the keyframes);
// the same without poses, ICP from its last estimate (..._KeyframeWithoutPoses); one k-d tree
// ICP alone at several settings (BM_ScanAlignment/source voxel cm/target voxel cm/iterations,
// the first frame's case); one projective ICP with its range image
// (BM_ProjectiveAlignment/iterations); masks cut to the scan's clusters, as the riwnet
// segmenter does (BM_MaskRefinement: frame 4's labelled moving cars drawn as blobs 15 px larger);
// the riwnet segmenter's static_check on those cut masks, neighbour poses by ICP from the ground
// truth's included (BM_StaticCheck).
// Goal (issue 13): <= 25 ms per keyframe. Run: ./build/tests/bench_lidar_motion (needs ../shared/data)
#include <riw/datasets/kitti_io.hpp>
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/lidar_motion/lidar_motion_segmenter.hpp>
#include <riw/lidar_motion/mask_refinement.hpp>
#include <riw/lidar_motion/projective_alignment.hpp>
#include <riw/lidar_motion/scan_motion.hpp>
#include <riw/lidar_motion/static_check.hpp>
#include <riw/segmentation/oracle_segmenter.hpp>

#include <opencv2/imgproc.hpp>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <memory>

#include "test_support.hpp"

namespace {

using namespace riw;

struct Frames {
  PointCloud previous, scan, next;
  SE3 T_prev_t, T_next_t;
  KittiCalibration calib;
  cv::Mat image;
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
    out->calib = seq.calibration();
    out->image = cv::Mat(376, 1241, CV_8UC3, cv::Scalar::all(0));
    return out;
  }();
  return f.get();
}

/// Frame 4 with its neighbour scans and the calibration, without poses.
SegmentationContext neighbourContext(const Frames& f) {
  SegmentationContext ctx;
  ctx.scan = &f.scan;
  ctx.previous_scan = &f.previous;
  ctx.next_scan = &f.next;
  ctx.calib = &f.calib;
  return ctx;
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

void BM_LidarMotionSegmenter_Keyframe(benchmark::State& state) {
  const Frames* f = frames();
  if (!f) {
    state.SkipWithError("no ../shared/data");
    return;
  }
  // What the pipeline gives: the previous frame's motion as the prediction of both.
  SegmentationContext ctx = neighbourContext(*f);
  ctx.T_t_tm1 = f->T_prev_t.inverse();
  ctx.T_t_t1 = f->T_prev_t;
  lidar_motion::LidarMotionSegmenter segmenter;
  size_t instances = 0, moving = 0;
  for (auto _ : state) {
    const InstanceMasks m = segmenter.segment(f->image, f->image, ctx);
    instances = m.scores.size();
    moving = static_cast<size_t>(std::count(m.moving_points.begin(), m.moving_points.end(), uint8_t{1}));
  }
  state.counters["instances"] = static_cast<double>(instances);
  state.counters["moving_points"] = static_cast<double>(moving);
}
BENCHMARK(BM_LidarMotionSegmenter_Keyframe)->Unit(benchmark::kMillisecond);

/// Frame 8 of kitti-mini 01 after frames 0-7 (untimed), as the pipeline gives it: world poses,
/// constant-velocity predictions of t-1 and t+1.
void BM_LidarMotionSegmenter_KeyframeWithFarNeighbours(benchmark::State& state) {
  if (!test::haveSharedData()) {
    state.SkipWithError("no ../shared/data");
    return;
  }
  const KittiSequence seq = KittiSequence::open(test::sharedData("kitti-mini/sequences/01"));
  const std::vector<SE3> cam0 = kitti::readPoses(test::sharedData("kitti-gt-poses/poses/01.txt"));
  const SE3 Tr = seq.calibration().T_cam0_velo;
  std::vector<PointCloud> scans;
  std::vector<SE3> world;
  for (size_t i = 0; i < 10; ++i) scans.push_back(seq.load(i).scan), world.push_back(Tr.inverse() * cam0.at(i) * Tr);
  const KittiCalibration calib = seq.calibration();
  const cv::Mat image(376, 1241, CV_8UC3, cv::Scalar::all(0));
  const auto context = [&](size_t t) {
    SegmentationContext ctx;
    ctx.scan = &scans[t];
    ctx.calib = &calib;
    ctx.frame = t;
    ctx.T_world_t = world[t];
    if (t > 0) ctx.previous_scan = &scans[t - 1], ctx.T_t_tm1 = world[t].inverse() * world[t - 1];
    ctx.next_scan = &scans[t + 1];
    if (ctx.T_t_tm1) ctx.T_t_t1 = ctx.T_t_tm1->inverse();
    return ctx;
  };
  size_t instances = 0;
  // Args: shift test on/off, ICP refinement on/off (off: the given poses), far neighbours used
  // (the first 1-3 of the default offsets 3, 6, 10), keyframe spacing (1: every frame, as
  // segment-eval runs, so t-1's image and pose come from keyframe t-1; 2: every other frame, as
  // the pipeline spaces them, so neither does and the far neighbours are frames 6, 2, 0).
  lidar_motion::LidarMotionSegmenterConfig config;
  config.motion.shift_test = state.range(0) != 0;
  if (state.range(1) == 0) config.refine_poses = lidar_motion::LidarMotionSegmenterConfig::Refine::kAuto;
  config.far_offsets.resize(static_cast<size_t>(std::clamp<int64_t>(state.range(2), 1, 3)));
  const auto every = static_cast<size_t>(std::clamp<int64_t>(state.range(3), 1, 2));
  // One segmenter throughout: restarting at frame 0 recycles the kept keyframes' image buffers,
  // as evicting old keyframes does on a long sequence (fresh 3.4 MB buffers fault their pages in).
  lidar_motion::LidarMotionSegmenter segmenter(config);
  for (auto _ : state) {
    state.PauseTiming();
    for (size_t t = 0; t < 8; t += every) segmenter.segment(image, image, context(t));
    state.ResumeTiming();
    instances = segmenter.segment(image, image, context(8)).scores.size();
  }
  state.counters["instances"] = static_cast<double>(instances);
}
BENCHMARK(BM_LidarMotionSegmenter_KeyframeWithFarNeighbours)
    ->ArgNames({"shift", "refine", "far", "every"})
    ->Args({1, 1, 3, 1})  // the defaults
    ->Args({0, 1, 3, 1})
    ->Args({1, 0, 3, 1})
    ->Args({0, 0, 3, 1})
    ->Args({1, 1, 1, 1})
    ->Args({1, 1, 2, 1})
    ->Args({1, 1, 3, 2})
    ->Unit(benchmark::kMillisecond);

/// Without poses in the context (segment-eval without --poses): two ICP refinements from the
/// segmenter's last estimate, primed here by one call.
void BM_LidarMotionSegmenter_KeyframeWithoutPoses(benchmark::State& state) {
  const Frames* f = frames();
  if (!f) {
    state.SkipWithError("no ../shared/data");
    return;
  }
  const SegmentationContext ctx = neighbourContext(*f);
  lidar_motion::LidarMotionSegmenter segmenter;
  segmenter.segment(f->image, f->image, ctx);
  size_t instances = 0;
  for (auto _ : state) instances = segmenter.segment(f->image, f->image, ctx).scores.size();
  state.counters["instances"] = static_cast<double>(instances);
}
BENCHMARK(BM_LidarMotionSegmenter_KeyframeWithoutPoses)->Unit(benchmark::kMillisecond);

/// The ICP's cost against its accuracy: source voxel (cm), target voxel (cm), iterations; the
/// first are the defaults.
void BM_ScanAlignment(benchmark::State& state) {
  const Frames* f = frames();
  if (!f) {
    state.SkipWithError("no ../shared/data");
    return;
  }
  lidar_motion::ScanAlignmentConfig c;
  c.source_voxel = static_cast<double>(state.range(0)) / 100.0;
  c.target_voxel = static_cast<double>(state.range(1)) / 100.0;
  c.max_iterations = static_cast<int>(state.range(2));
  double error_cm = 0;
  lidar_motion::ScanAlignment a;
  for (auto _ : state) {
    a = lidar_motion::alignScans(f->next, f->scan, f->T_prev_t, c);
    error_cm = 100.0 * (f->T_next_t * a.T_target_source).translation().norm();
  }
  state.counters["error_vs_gt_cm"] = error_cm;
  state.counters["iterations"] = a.iterations;
  state.counters["matches"] = static_cast<double>(a.matches);
}
BENCHMARK(BM_ScanAlignment)
    ->Args({120, 60, 10})
    ->Args({200, 60, 10})
    ->Args({120, 100, 10})
    ->Args({200, 100, 10})
    ->Args({120, 60, 5})
    ->Args({200, 100, 5})
    ->Unit(benchmark::kMillisecond);

/// The projective ICP the segmenter runs from a prediction: scan t (source voxel 1.2 m) against
/// frame 5's range image, from the previous frame's motion, at several iteration counts (the first is the default); the
/// image is built per iteration, as per keyframe.
void BM_ProjectiveAlignment(benchmark::State& state) {
  const Frames* f = frames();
  if (!f) {
    state.SkipWithError("no ../shared/data");
    return;
  }
  const lidar_motion::ScanAlignmentConfig c;
  lidar_motion::ProjectiveAlignmentConfig pc;
  pc.max_iterations = static_cast<int>(state.range(0));
  const std::vector<Eigen::Vector3f> source = lidar_motion::usablePoints(f->scan, c.min_range, c.max_range, c.source_voxel);
  double error_cm = 0;
  lidar_motion::ScanAlignment a;
  for (auto _ : state) {
    const lidar_motion::NeighbourImage image(f->next, slam::RangeImageGeometry{}, pc);
    a = lidar_motion::alignToImage(source, image, f->T_prev_t.inverse(), c);
    error_cm = 100.0 * (a.T_target_source * f->T_next_t.inverse()).translation().norm();
  }
  state.counters["error_vs_gt_cm"] = error_cm;
  state.counters["iterations"] = a.iterations;
  state.counters["matches"] = static_cast<double>(a.matches);
  state.counters["source_points"] = static_cast<double>(source.size());
}
BENCHMARK(BM_ProjectiveAlignment)->Arg(6)->Arg(10)->Arg(4)->Unit(benchmark::kMillisecond);

}  // namespace

/// Frame 4's labelled moving cars as masks 15 px larger, the blobs a network draws.
InstanceMasks labelBlobs(const Frames& f) {
  InstanceMasks blobs = masksFromLabels(f.scan, f.calib, f.image.size(), 2);
  cv::dilate(blobs.ids, blobs.ids, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(31, 31)));
  return blobs;
}

void BM_MaskRefinement(benchmark::State& state) {
  const Frames* f = frames();
  if (!f) {
    state.SkipWithError("no ../shared/data");
    return;
  }
  const InstanceMasks blobs = labelBlobs(*f);
  lidar_motion::MaskRefinementCounts counts;
  for (auto _ : state) benchmark::DoNotOptimize(lidar_motion::refineMasksWithScan(blobs, f->scan, f->calib, {}, &counts));
  state.counters["instances"] = static_cast<double>(counts.instances);
  state.counters["cut"] = static_cast<double>(counts.cut);
  state.counters["points"] = static_cast<double>(f->scan.size());
}
BENCHMARK(BM_MaskRefinement)->Unit(benchmark::kMillisecond);

void BM_StaticCheck(benchmark::State& state) {
  const Frames* f = frames();
  if (!f) {
    state.SkipWithError("no ../shared/data");
    return;
  }
  const InstanceMasks blobs = labelBlobs(*f);
  lidar_motion::MaskObjects objects;
  const InstanceMasks cut = lidar_motion::refineMasksWithScan(blobs, f->scan, f->calib, {}, nullptr, &objects);
  SegmentationContext ctx = neighbourContext(*f);
  ctx.T_t_tm1 = f->T_prev_t.inverse();  // the ground truth's, refined by ICP as the segmenter does
  ctx.T_t_t1 = f->T_next_t.inverse();
  lidar_motion::ContextNeighbours neighbours;
  lidar_motion::StaticCheckCounts counts;
  for (auto _ : state)
    benchmark::DoNotOptimize(lidar_motion::dropStaticMasks(cut, objects, f->scan, f->calib, neighbours.of(ctx), {}, &counts));
  state.counters["judged"] = static_cast<double>(counts.judged);
  state.counters["dropped"] = static_cast<double>(counts.dropped);
}
BENCHMARK(BM_StaticCheck)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
