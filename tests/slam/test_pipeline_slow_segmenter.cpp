// The pipeline with a segmenter slower than its keyframes (SegmentationPolicy), on the real
// frames of kitti-mini 01 with a segmenter the test holds up: under kAsync every frame is
// processed while the segmenter is stuck after the first keyframe (tracking waits
// max_mask_wait_ms at most), the segmenter then takes the newest keyframe and skips the older
// waiting ones; under kWait tracking waits until the masks come.
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/slam/pipeline/pipeline.hpp>

#include <gtest/gtest.h>

#include <chrono>
#include <thread>
#include <vector>

#include "gated_segmenter.hpp"
#include "test_support.hpp"

namespace riw::slam {
namespace {

constexpr size_t kFrames = 7;

std::vector<PipelineFrame> loadFrames() {
  const KittiSequence seq = KittiSequence::open(test::sharedData("kitti-mini/sequences/01"));
  FrameContent content;
  content.image = true;
  content.labels = false;
  std::vector<PipelineFrame> frames;
  for (size_t i = 0; i < kFrames; ++i) {
    Frame f = seq.load(i, content);
    PipelineFrame pf;
    pf.index = i;
    pf.scan = std::move(f.scan);
    pf.image = std::move(f.image);
    frames.push_back(std::move(pf));
  }
  return frames;
}

/// Every frame a keyframe (no frame sees 99 % of its reference), no map, no estimate rejected
/// for leaving the prediction (tracking then never fails here): quick and predictable.
PipelineConfig everyFrameAKeyframe(SegmentationPolicy policy) {
  PipelineConfig config;
  config.segmentation_policy = policy;
  config.keyframes.min_visible_ratio = 0.99;
  config.visual.max_prediction_deviation_m = 100;
  config.visual.max_prediction_deviation_deg = 180;
  config.fuse_map = false;
  return config;
}

TEST(PipelineSlowSegmenter, AsyncTrackingNeverWaitsForAStuckSegmenterWhichThenTakesTheNewestKeyframe) {
  RIW_REQUIRE_DATA("kitti-mini/sequences/01");
  const KittiSequence seq = KittiSequence::open(test::sharedData("kitti-mini/sequences/01"));
  std::vector<PipelineFrame> frames = loadFrames();
  GatedSegmenter::Gate gate;
  gate.free_calls = 1;  // the first keyframe's masks, which every policy waits for
  const PipelineConfig config = everyFrameAKeyframe(SegmentationPolicy::kAsync);
  Pipeline pipeline(config, seq.calibration(), seq.imageSize(), std::make_unique<GatedSegmenter>(&gate));
  // Frames 0-5 while the segmenter is stuck on keyframe 1 (it gets keyframe k with image k + 1).
  for (size_t i = 0; i + 1 < kFrames; ++i) pipeline.process(std::move(frames[i]));
  EXPECT_EQ(gate.startedCount(), 2);
  ASSERT_EQ(pipeline.keyframeReports().size(), 1u);  // keyframe 0; 1 has no masks yet
  const SampleStats waits = pipeline.timings().stats("segmentation_wait");
  // Frames 2-5 found their reference poor and waited max_mask_wait_ms (+ scheduling); frame 1
  // waited for keyframe 0's masks unless they were there already.
  EXPECT_GE(waits.count, 4u);
  EXPECT_LT(waits.max, config.max_mask_wait_ms + 300.0);
  for (size_t i = 1; i + 1 < kFrames; ++i) EXPECT_TRUE(pipeline.frameReports()[i].keyframe) << i;
  // Keyframes 2-4 were submitted meanwhile (keyframe 5 waits for image 6): once free, the
  // segmenter takes 4 and skips 2 and 3.
  gate.release();
  gate.waitStarted(3);
  pipeline.process(std::move(frames.back()));  // submits keyframe 5
  gate.waitStarted(4);
  pipeline.finish();  // submits keyframe 6 (with its own image as t+1)
  const std::vector<KeyframeReport>& kfs = pipeline.keyframeReports();
  ASSERT_EQ(kfs.size(), kFrames);
  const std::vector<bool> segmented{true, true, false, false, true, true, true};
  for (size_t k = 0; k < kFrames; ++k) {
    EXPECT_EQ(kfs[k].frame, k);
    EXPECT_EQ(kfs[k].segmented, segmented[k]) << "keyframe " << k;
    EXPECT_EQ(kfs[k].segmentation_skipped, !segmented[k]) << "keyframe " << k;
    EXPECT_FALSE(kfs[k].masks_late) << "keyframe " << k;  // none waited max_mask_lag frames
    EXPECT_EQ(kfs[k].instances, segmented[k] ? 1u : 0u) << "keyframe " << k;
    // Each became the reference unmasked when the frame after it found its own reference poor
    // (keyframe 0 had its masks first); keyframe 6 never had a frame after it.
    EXPECT_EQ(kfs[k].tracked_before_masks, k >= 1 && k <= 5) << "keyframe " << k;
  }
  EXPECT_EQ(gate.startedCount(), 5);  // keyframes 0, 1, 4, 5, 6
}

TEST(PipelineSlowSegmenter, AsyncRefinesKeyframesWithoutMasksOnceTheyAreMaxMaskLagFramesLate) {
  RIW_REQUIRE_DATA("kitti-mini/sequences/01");
  const KittiSequence seq = KittiSequence::open(test::sharedData("kitti-mini/sequences/01"));
  std::vector<PipelineFrame> frames = loadFrames();
  GatedSegmenter::Gate gate;
  gate.free_calls = 1;
  PipelineConfig config = everyFrameAKeyframe(SegmentationPolicy::kAsync);
  config.max_mask_lag = 1;
  Pipeline pipeline(config, seq.calibration(), seq.imageSize(), std::make_unique<GatedSegmenter>(&gate));
  for (size_t i = 0; i < 6; ++i) pipeline.process(std::move(frames[i]));
  // Keyframe k is submitted with frame k + 1 and late one frame later: 1-3 are LiDAR-refined
  // without masks while the segmenter is still stuck on keyframe 1 (its result is dropped).
  ASSERT_EQ(pipeline.keyframeReports().size(), 4u);
  gate.release();
  gate.waitStarted(3);  // keyframe 4, before finish() submits 5 (which would make 4 skipped)
  pipeline.finish();
  const std::vector<KeyframeReport>& kfs = pipeline.keyframeReports();
  ASSERT_EQ(kfs.size(), 6u);
  for (size_t k = 0; k < kfs.size(); ++k) {
    const bool late = k >= 1 && k <= 3;
    EXPECT_EQ(kfs[k].frame, k);
    EXPECT_EQ(kfs[k].masks_late, late) << "keyframe " << k;
    EXPECT_EQ(kfs[k].segmented, !late) << "keyframe " << k;
    EXPECT_FALSE(kfs[k].segmentation_skipped) << "keyframe " << k;
    EXPECT_TRUE(kfs[k].lidar.converged) << "keyframe " << k;
  }
  EXPECT_EQ(gate.startedCount(), 4);  // keyframes 0, 1 (dropped), 4, 5: 2 and 3 were cancelled queued
}

TEST(PipelineSlowSegmenter, WaitPolicyWaitsForTheMasksOfEveryKeyframe) {
  RIW_REQUIRE_DATA("kitti-mini/sequences/01");
  const KittiSequence seq = KittiSequence::open(test::sharedData("kitti-mini/sequences/01"));
  std::vector<PipelineFrame> frames = loadFrames();
  GatedSegmenter::Gate gate;
  Pipeline pipeline(everyFrameAKeyframe(SegmentationPolicy::kWait), seq.calibration(), seq.imageSize(),
                    std::make_unique<GatedSegmenter>(&gate));
  pipeline.process(std::move(frames[0]));
  // Frame 1 needs keyframe 0's masks before it is tracked: it cannot end before the gate opens.
  std::thread opener([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    gate.release();
  });
  pipeline.process(std::move(frames[1]));
  // Not a count of waits: on a loaded machine frame 1's own work can outlast the 300 ms, and
  // then the masks are there when it asks.
  EXPECT_TRUE(gate.isOpen());
  opener.join();
  EXPECT_GE(pipeline.timings().stats("frame_total").max, 299.0);
  for (size_t i = 2; i < kFrames; ++i) pipeline.process(std::move(frames[i]));
  pipeline.finish();
  // Each frame waits for the previous keyframe's masks before it is tracked, then becomes a
  // keyframe itself: all are segmented, none tracked against unmasked.
  const std::vector<KeyframeReport>& kfs = pipeline.keyframeReports();
  ASSERT_EQ(kfs.size(), kFrames);
  for (size_t k = 0; k < kfs.size(); ++k) {
    EXPECT_EQ(kfs[k].frame, k);
    EXPECT_TRUE(kfs[k].segmented) << "keyframe " << k;
    EXPECT_FALSE(kfs[k].segmentation_skipped) << "keyframe " << k;
    EXPECT_FALSE(kfs[k].tracked_before_masks) << "keyframe " << k;
  }
  EXPECT_EQ(gate.startedCount(), static_cast<int>(kFrames));
}

}  // namespace
}  // namespace riw::slam
