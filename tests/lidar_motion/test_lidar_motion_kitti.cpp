// The LiDAR motion test on real KITTI scans (kitti-mini, ground-truth poses, both neighbours):
// the SemanticKITTI-MOS moving-point IoU on 01 and 07, and moving clusters on 05, where no car
// moves. kitti-mini 08 has no trustworthy poses in its first frames (../shared/data/README).
#include <riw/datasets/kitti_io.hpp>
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/lidar_motion/autolabel.hpp>
#include <riw/lidar_motion/lidar_motion_segmenter.hpp>
#include <riw/lidar_motion/scan_motion.hpp>
#include <riw/lidar_motion/static_check.hpp>
#include <riw/segmentation/moving_point_iou.hpp>
#include <riw/slam/pipeline/pipeline.hpp>

#include <gtest/gtest.h>

#include <cstdio>

#include "test_support.hpp"

namespace riw::lidar_motion {
namespace {

struct SequenceScore {
  MovingPointCounts counts;
  size_t clusters = 0, frames = 0;
};

SequenceScore scoreSequence(const std::string& name) {
  const KittiSequence seq = KittiSequence::open(test::sharedData("kitti-mini/sequences/" + name));
  const std::vector<SE3> cam0 = kitti::readPoses(test::sharedData("kitti-gt-poses/poses/" + name + ".txt"));
  const SE3 Tr = seq.calibration().T_cam0_velo, Tr_inv = Tr.inverse();
  auto velo = [&](size_t i) { return Tr_inv * cam0.at(i) * Tr; };  // T_world_velo
  std::vector<PointCloud> scans;
  FrameContent what;
  what.labels = true;
  for (size_t i = 0; i < seq.size(); ++i) scans.push_back(seq.load(i, what).scan);
  SequenceScore s;
  for (size_t i = 1; i + 1 < scans.size(); ++i) {
    const NeighbourScan previous{&scans[i - 1], velo(i - 1).inverse() * velo(i)};
    const NeighbourScan next{&scans[i + 1], velo(i + 1).inverse() * velo(i)};
    const ScanMotion m = detectMovingClusters(scans[i], {previous, next}, ScanMotionConfig{});
    s.counts += countMovingPoints(scans[i].label, m.moving);
    s.clusters += m.clusters.size();
    ++s.frames;
  }
  std::printf("kitti-mini %s: moving-point IoU %.1f %% (TP %zu, FP %zu, FN %zu), %.2f moving clusters per frame\n",
              name.c_str(), 100.0 * s.counts.iou(), s.counts.true_positives, s.counts.false_positives,
              s.counts.false_negatives, static_cast<double>(s.clusters) / static_cast<double>(s.frames));
  return s;
}

TEST(LidarMotionKitti, MovingPointIouAndFalseClustersOnRealScans) {
  RIW_REQUIRE_DATA("kitti-mini/sequences/01", "kitti-mini/sequences/05", "kitti-mini/sequences/07",
                   "kitti-gt-poses/poses");
  const SequenceScore s01 = scoreSequence("01"), s05 = scoreSequence("05"), s07 = scoreSequence("07");
  EXPECT_EQ(s01.frames, 8u);
  // Measured (printed): 01 IoU 77.3 % (FP 162 points), 05 54.6 % (FP 10), 07 0 % (its 1,422
  // moving points are missed, FP 0: slow movers inside building-sized clusters). Limits: IoU at
  // 1/1.5 of those, false positives at most 100 points on 05 and 07 (static scenes stay static).
  EXPECT_GE(s01.counts.iou(), 0.51);
  EXPECT_GE(s05.counts.iou(), 0.36);
  EXPECT_LE(s05.counts.false_positives, 100u);
  EXPECT_LE(s07.counts.false_positives, 100u);
}

/// The lidar-motion segmenter as segment-eval runs it without poses: every frame, the
/// neighbours that exist, the motion estimated by its own ICP.
MovingPointCounts scoreOnline(const std::string& name) {
  const KittiSequence seq = KittiSequence::open(test::sharedData("kitti-mini/sequences/" + name), "", false);
  std::vector<PointCloud> scans;
  for (size_t i = 0; i < seq.size(); ++i) scans.push_back(seq.load(i).scan);
  LidarMotionSegmenter segmenter;
  MovingPointCounts c;
  for (size_t t = 0; t < scans.size(); ++t) {
    SegmentationContext ctx;
    ctx.scan = &scans[t];
    if (t > 0) ctx.previous_scan = &scans[t - 1];
    if (t + 1 < scans.size()) ctx.next_scan = &scans[t + 1];
    c += countMovingPoints(scans[t].label, segmenter.segment(cv::Mat(), cv::Mat(), ctx).moving_points);
  }
  std::printf("kitti-mini %s online: moving-point IoU %.1f %% (TP %zu, FP %zu, FN %zu)\n", name.c_str(), 100.0 * c.iou(),
              c.true_positives, c.false_positives, c.false_negatives);
  return c;
}

TEST(LidarMotionKitti, TheSegmenterEstimatesTheMotionItself) {
  RIW_REQUIRE_DATA("kitti-mini/sequences/01", "kitti-mini/sequences/05", "kitti-mini/sequences/08");
  // Measured: 01 68.4 % (FP 203), 05 55.1 % (FP 10), 08 7.8 % (FP 372: its moving cars creep
  // at 0.25-1 m/s, 2.5-10 cm between scans, far below the see-through margin). Limits: IoU at
  // 1/1.5 of those; 05 (no car moves in view) at most 100 false points.
  const MovingPointCounts c01 = scoreOnline("01"), c05 = scoreOnline("05"), c08 = scoreOnline("08");
  EXPECT_GE(c01.iou(), 0.45);
  EXPECT_GE(c05.iou(), 0.36);
  EXPECT_LE(c05.false_positives, 100u);
  EXPECT_GE(c08.iou(), 0.052);
}

TEST(LidarMotionKitti, AutolabelWithBothTimeDirections) {
  RIW_REQUIRE_DATA("kitti-mini/sequences/01", "kitti-mini/sequences/05", "kitti-gt-poses/poses");
  for (const std::string name : {"01", "05"}) {
    const KittiSequence seq = KittiSequence::open(test::sharedData("kitti-mini/sequences/" + name), "", false);
    const std::vector<SE3> cam0 = kitti::readPoses(test::sharedData("kitti-gt-poses/poses/" + name + ".txt"));
    const SE3 Tr = seq.calibration().T_cam0_velo;
    std::vector<SE3> poses;
    std::vector<PointCloud> scans;
    for (size_t i = 0; i < seq.size(); ++i) {
      poses.push_back(Tr.inverse() * cam0.at(i) * Tr);
      scans.push_back(seq.load(i).scan);
    }
    MovingPointCounts tests_only, c;
    const AutolabelConfig config;
    TwoWayTracker tracker(config.motion, config.track_frames);
    std::vector<TwoWayTracker::Frame> labelled;
    for (size_t t = 0; t < scans.size(); ++t) {
      ScanMotion m = labelFrame(t, scans.size(), [&](size_t i) -> const PointCloud& { return scans[i]; }, poses, config);
      tests_only += countMovingPoints(scans[t].label, m.moving);
      for (auto& f : tracker.push({t, scans[t], std::move(m)}, poses[t])) labelled.push_back(std::move(f));
    }
    for (auto& f : tracker.finish()) labelled.push_back(std::move(f));
    ASSERT_EQ(labelled.size(), scans.size());
    for (const auto& f : labelled) c += countMovingPoints(scans[f.index].label, f.motion.moving);
    std::printf("kitti-mini %s autolabel, tests alone: moving-point IoU %.1f %% (FP %zu)\n", name.c_str(),
                100.0 * tests_only.iou(), tests_only.false_positives);
    std::printf("kitti-mini %s autolabel: moving-point IoU %.1f %% (TP %zu, FP %zu, FN %zu)\n", name.c_str(),
                100.0 * c.iou(), c.true_positives, c.false_positives, c.false_negatives);
    // Measured at ground-truth poses: 01 81.0 % by the tests, 83.2 % tracked (FP 236 -> 281);
    // 05 88.9 % both (FP 15). Limits at about 1/1.25; tracking must not lose.
    EXPECT_GE(c.iou(), name == "01" ? 0.66 : 0.71) << name;
    EXPECT_GE(c.iou(), tests_only.iou()) << name;
    if (name == "05") {
      EXPECT_LE(c.false_positives, 100u);
    }
  }
}

TEST(LidarMotionKitti, InThePipelineItRemovesMovingPointsTheCameraDoesNotSee) {
  // kitti-mini 01 (highway): the pipeline hands the segmenter scans t-1, t+1 and their
  // predicted poses; the flagged points leave the keyframes' scans, moving cars included.
  RIW_REQUIRE_DATA("kitti-mini/sequences/01");
  const KittiSequence seq = KittiSequence::open(test::sharedData("kitti-mini/sequences/01"));
  // Masks at a fixed lag: every keyframe is segmented whatever the machine's load (the segmenter
  // runs below tracking's priority and under a loaded ctest could fall behind and skip one).
  slam::PipelineConfig config;
  config.deterministic_masks = true;
  slam::Pipeline pipeline(config, seq.calibration(), seq.imageSize(), std::make_unique<LidarMotionSegmenter>());
  FrameContent content;
  content.image = true;
  for (size_t i = 0; i < seq.size(); ++i) {
    Frame f = seq.load(i, content);
    slam::PipelineFrame pf;
    pf.index = i;
    pf.scan = std::move(f.scan);
    pf.image = std::move(f.image);
    pipeline.process(std::move(pf));
  }
  pipeline.finish();
  size_t flagged = 0, removed_by_filter = 0, segmented = 0;
  for (const slam::KeyframeReport& k : pipeline.keyframeReports()) {
    flagged += k.dynamic.flag_removed;  // flagged and outside the masks: out of the camera's view
    removed_by_filter += k.dynamic.removed();
    segmented += k.segmented;
    EXPECT_TRUE(k.warning.find("segmenter failed") == std::string::npos) << k.warning;
  }
  EXPECT_EQ(segmented, pipeline.keyframeReports().size());
  std::printf("kitti-mini 01 pipeline: %zu points removed by the dynamic filter, %zu flagged outside the masks\n",
              removed_by_filter, flagged);
  // Measured: 2,213 points removed, 146 of them flagged outside the masks, the same under load
  // (with masks as ready: 1,936-1,983 and 91-223); the limits stay as set then.
  EXPECT_GT(flagged, 30u);
  EXPECT_GT(removed_by_filter, 1290u);
  // What was removed is mostly moving (the labels travel with the removed points).
  const PointCloud& removed = pipeline.removedPointsWorld();
  size_t moving = 0;
  for (uint32_t l : removed.label) moving += isMovingClass(labelClass(l));
  ASSERT_EQ(removed.label.size(), removed.size());
  EXPECT_GT(moving, removed.size() / 2);
}

/// Car instances (SemanticKITTI class `label`, >= 100 points within 40 m) of frames 1-8 of a
/// kitti-mini sequence, and how many of them stand still against t-1 and t+1 at the poses
/// ContextNeighbours estimates (no ground truth: 08 has none).
struct StillCars {
  size_t cars = 0, still = 0;
  size_t seen_moving = 0;  // of the cars, seen through by t-1 or t+1 (seenMoving)
  size_t fences = 0, fences_seen_moving = 0;  // frames with 100+ fence points (class 51), and seen moving
};

StillCars stillCars(const std::string& name, uint32_t label) {
  const KittiSequence seq = KittiSequence::open(test::sharedData("kitti-mini/sequences/" + name));
  FrameContent what;
  what.labels = true;
  std::vector<PointCloud> scans;
  for (size_t i = 0; i < seq.size(); ++i) scans.push_back(seq.load(i, what).scan);
  StillCars s;
  ContextNeighbours source;
  for (size_t i = 1; i + 1 < scans.size(); ++i) {
    SegmentationContext ctx;
    ctx.scan = &scans[i];
    ctx.previous_scan = &scans[i - 1];
    ctx.next_scan = &scans[i + 1];
    const std::vector<NeighbourScan>& neighbours = source.of(ctx);
    std::map<uint32_t, std::vector<uint32_t>> instances;
    for (uint32_t p = 0; p < scans[i].size(); ++p)
      if ((scans[i].label[p] & 0xFFFF) == label && scans[i].xyz[p].norm() < 40.f) instances[scans[i].label[p] >> 16].push_back(p);
    for (const auto& [id, points] : instances) {
      if (points.size() < 100) continue;
      ++s.cars;
      s.still += standsStill(scans[i], points, neighbours, StaticCheckConfig{});
      s.seen_moving += seenMoving(scans[i], points, neighbours, StaticCheckConfig{});
    }
    std::vector<uint32_t> fence;
    for (uint32_t p = 0; p < scans[i].size(); ++p)
      if ((scans[i].label[p] & 0xFFFF) == 51 && scans[i].xyz[p].norm() < 40.f) fence.push_back(p);
    if (fence.size() < 100) continue;
    ++s.fences;
    s.fences_seen_moving += seenMoving(scans[i], fence, neighbours, StaticCheckConfig{});
  }
  std::printf("kitti-mini %s: %zu of %zu cars (class %u) stand still, %zu seen moving; fences seen moving in %zu of %zu frames\n",
              name.c_str(), s.still, s.cars, label, s.seen_moving, s.fences_seen_moving, s.fences);
  return s;
}

TEST(LidarMotionKitti, ParkedCarsStandStillFencesAreNotSeenThroughMovingCarsAre) {
  RIW_REQUIRE_DATA("kitti-mini/sequences/01", "kitti-mini/sequences/05", "kitti-mini/sequences/08");
  constexpr uint32_t kCar = 10, kMovingCar = 252;
  const StillCars parked05 = stillCars("05", kCar), moving01 = stillCars("01", kMovingCar);
  const StillCars waiting08 = stillCars("08", kMovingCar);
  // Measured (printed): 05 13 of 13 parked cars stand still, 01 0 of 8 moving cars, 08 14 of
  // its 24 labelled-moving car instances. Seen through (the test for structures larger than a
  // car): 0 of 05's parked cars, 8 of 8 of 01's moving ones; fences in 0 of 8 frames of each.
  ASSERT_GT(parked05.cars, 10u);
  EXPECT_GE(parked05.still * 5, parked05.cars * 4);
  EXPECT_LE(parked05.seen_moving, 1u);
  ASSERT_GT(moving01.cars, 5u);
  EXPECT_EQ(moving01.still, 0u);
  EXPECT_GE(moving01.seen_moving * 5, moving01.cars * 4);
  for (const StillCars* s : {&parked05, &moving01, &waiting08}) {
    EXPECT_GE(s->fences, 4u);
    EXPECT_EQ(s->fences_seen_moving, 0u);
  }
  // 08's labelled-moving cars beside the road wait at the junction in these frames: they stand
  // still, which is why the riwnet segmenter's static_check is off by default.
  EXPECT_GE(waiting08.still, waiting08.cars / 2);
}

}  // namespace
}  // namespace riw::lidar_motion
