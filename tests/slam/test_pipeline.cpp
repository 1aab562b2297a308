// The DV-LOAM pipeline on real KITTI frames (kitti-mini 01 highway, 07 urban): visual tracking on
// LiDAR depth, keyframe LiDAR refinement, oracle masks from SemanticKITTI labels.
#include <riw/datasets/kitti_io.hpp>
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/segmentation/oracle_segmenter.hpp>
#include <riw/slam/pipeline/pipeline.hpp>
#include <riw/slam/trajectory_metrics.hpp>

#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <optional>
#include <thread>

#include "test_support.hpp"

namespace riw::slam {
namespace {

struct RunResult {
  std::vector<SE3> poses;
  std::vector<KeyframeReport> keyframes;
  size_t removed_world = 0;
  const MapFusion* fusion = nullptr;
};

RunResult runOn(const std::string& seq_name, std::unique_ptr<MotionSegmenter> segmenter,
                PipelineMode mode = PipelineMode::kVisualLidar, PipelineConfig config = {}) {
  const KittiSequence seq = KittiSequence::open(test::sharedData("kitti-mini/sequences/" + seq_name));
  config.mode = mode;
  Pipeline pipeline(config, seq.calibration(), seq.imageSize(), std::move(segmenter));
  FrameContent content;
  content.image = true;
  for (size_t i = 0; i < seq.size(); ++i) {
    Frame f = seq.load(i, content);
    PipelineFrame pf;
    pf.index = i;
    pf.scan = std::move(f.scan);
    pf.image = std::move(f.image);
    pipeline.process(std::move(pf));
  }
  pipeline.finish();
  RunResult r;
  r.poses = pipeline.posesCam0();
  r.keyframes = pipeline.keyframeReports();
  r.removed_world = pipeline.removedPointsWorld().size();
  return r;
}

std::vector<SE3> groundTruth(const std::string& seq_name) {
  return kitti::readPoses(test::sharedData("kitti-mini/poses/" + seq_name + ".txt"));
}

TEST(Pipeline, VisualLidarOnRealUrbanFramesStaysWithinAFewMillimetresPerFrame) {
  RIW_REQUIRE_DATA("kitti-mini/sequences", "kitti-mini/poses");
  const RunResult r = runOn("07", nullptr);
  ASSERT_EQ(r.poses.size(), 10u);
  const RpeResult rpe = relativePoseErrorFrames(groundTruth("07"), r.poses);
  std::printf("kitti-mini 07 visual-lidar: RPE %.2f mm, %.4f deg\n", 1000 * rpe.trans_rmse_m, rpe.rot_rmse_deg);
  // Measured 4.89 mm, 0.0176 deg (KISS-ICP: 27 mm on the same frames); limits 1.5x those.
  EXPECT_LT(rpe.trans_rmse_m, 0.0073);
  EXPECT_LT(rpe.rot_rmse_deg, 0.027);
  EXPECT_GE(r.keyframes.size(), 2u);
  EXPECT_EQ(r.removed_world, 0u);  // no segmenter: nothing is removed
}

TEST(Pipeline, OracleMasksRemoveMovingCarsOnTheHighwayWithoutHurtingTracking) {
  RIW_REQUIRE_DATA("kitti-mini/sequences", "kitti-mini/poses");
  const RunResult none = runOn("01", nullptr);
  const RunResult oracle = runOn("01", std::make_unique<OracleSegmenter>());
  const std::vector<SE3> gt = groundTruth("01");
  const RpeResult rpe_none = relativePoseErrorFrames(gt, none.poses);
  const RpeResult rpe_oracle = relativePoseErrorFrames(gt, oracle.poses);
  std::printf("kitti-mini 01 visual-lidar: RPE none %.2f cm, oracle %.2f cm\n", 100 * rpe_none.trans_rmse_m,
              100 * rpe_oracle.trans_rmse_m);
  // Measured 1.84 / 1.86 cm (KISS-ICP: 6.7 cm); limits 1.5x.
  EXPECT_LT(rpe_none.trans_rmse_m, 0.028);
  EXPECT_LT(rpe_oracle.trans_rmse_m, 0.028);
  size_t masked = 0, instances = 0;
  for (const auto& k : oracle.keyframes) {
    masked += k.dynamic.mask_removed;
    instances += k.instances;
  }
  // 01 has 3,152 moving-car points over its 10 frames, about a third of them in the camera's view.
  EXPECT_GT(masked, 300u);
  EXPECT_GT(instances, 0u);
  EXPECT_EQ(oracle.removed_world, masked + [&] {
    size_t c = 0;
    for (const auto& k : oracle.keyframes) c += k.dynamic.cluster_removed;
    return c;
  }());
}

/// The oracle, answering only after `delay_ms`: a slow network.
class SlowOracle : public MotionSegmenter {
 public:
  explicit SlowOracle(int delay_ms) : delay_ms_(delay_ms) {}
  std::string name() const override { return "slow-oracle"; }
  InstanceMasks segment(const cv::Mat& a, const cv::Mat& b, const SegmentationContext& ctx) override {
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms_));
    return oracle_.segment(a, b, ctx);
  }

 private:
  int delay_ms_;
  OracleSegmenter oracle_;
};

// On 07 the keyframes stay good references, so masks are taken when ready: without
// deterministic_masks the slow oracle's poses differ from frame 8 on.
TEST(Pipeline, DeterministicMasksMakeTheResultIndependentOfTheSegmentersSpeed) {
  RIW_REQUIRE_DATA("kitti-mini/sequences", "kitti-mini/poses");
  PipelineConfig config;
  config.deterministic_masks = true;
  const RunResult fast = runOn("07", std::make_unique<OracleSegmenter>(), PipelineMode::kVisualLidar, config);
  const RunResult slow = runOn("07", std::make_unique<SlowOracle>(150), PipelineMode::kVisualLidar, config);
  ASSERT_EQ(fast.poses.size(), 10u);
  ASSERT_EQ(slow.poses.size(), fast.poses.size());
  ASSERT_EQ(slow.keyframes.size(), fast.keyframes.size());
  for (size_t i = 0; i < fast.poses.size(); ++i)
    EXPECT_EQ(fast.poses[i].matrix(), slow.poses[i].matrix()) << "frame " << i;
  for (size_t k = 0; k < fast.keyframes.size(); ++k) {
    EXPECT_EQ(fast.keyframes[k].frame, slow.keyframes[k].frame);
    EXPECT_EQ(fast.keyframes[k].dynamic.mask_removed, slow.keyframes[k].dynamic.mask_removed);
  }
  EXPECT_LT(relativePoseErrorFrames(groundTruth("07"), fast.poses).trans_rmse_m, 0.0073);  // as without masks
}

TEST(Pipeline, LidarModeRunsLidarOdometryOnEveryFrame) {
  RIW_REQUIRE_DATA("kitti-mini/sequences", "kitti-mini/poses");
  const RunResult r = runOn("07", nullptr, PipelineMode::kLidar);
  ASSERT_EQ(r.poses.size(), 10u);
  const RpeResult rpe = relativePoseErrorFrames(groundTruth("07"), r.poses);
  std::printf("kitti-mini 07 lidar mode: RPE %.2f mm\n", 1000 * rpe.trans_rmse_m);
  EXPECT_LT(rpe.trans_rmse_m, 0.0104);  // measured 6.92 mm, limit 1.5x
}

TEST(Pipeline, ConfigSectionsAndUnknownKeys) {
  ConfigReader reader = ConfigReader::fromString(R"(
mode: lidar
max_segmentation_lag: 4
segmentation_lookahead: 2
segmentation_niceness: 4
deterministic_masks: true
keyframes: {max_interval: 3}
fusion: {resolution: 0.3, moving: {enabled: false}}
)",
                                                 "pipeline.yaml");
  const PipelineConfig c = PipelineConfig::fromConfig(reader);
  reader.finish();
  EXPECT_EQ(c.mode, PipelineMode::kLidar);
  EXPECT_EQ(c.max_segmentation_lag, 4);
  EXPECT_EQ(c.segmentation_lookahead, 2);
  EXPECT_EQ(c.segmentation_niceness, 4);
  EXPECT_EQ(c.keyframes.max_interval, 3);
  EXPECT_DOUBLE_EQ(c.fusion.resolution, 0.3);
  EXPECT_TRUE(c.deterministic_masks);
  EXPECT_FALSE(PipelineConfig{}.deterministic_masks);
  EXPECT_FALSE(c.fusion.moving.enabled);
  ConfigReader bad = ConfigReader::fromString("keyframes: {max_intervall: 3}\n", "pipeline.yaml");
  PipelineConfig::fromConfig(bad);
  try {
    bad.finish();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("pipeline.yaml:1: unknown key 'keyframes.max_intervall'"), std::string::npos)
        << e.what();
  }
  // Enum values name the file and line of the bad value.
  const auto enumError = [](const std::string& yaml) {
    ConfigReader r = ConfigReader::fromString(yaml, "m.yaml");
    try {
      PipelineConfig::fromConfig(r);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(enumError("fuse_map: true\nmode: stereo\n"), "m.yaml:2: 'mode' = 'stereo' is not one of: lidar, visual-lidar");
  EXPECT_EQ(enumError("segmentation_policy: later\n"),
            "m.yaml:1: 'segmentation_policy' = 'later' is not one of: wait, async");
  EXPECT_EQ(enumError("visual:\n  alignment:\n    loss: cauchy\n").substr(0, 9), "m.yaml:3:");
}

/// Records what the pipeline gives a segmenter that asks for the neighbour scans.
class ScanRecordingSegmenter final : public MotionSegmenter {
 public:
  struct Call {
    size_t scan_points = 0, previous_points = 0, next_points = 0;
    std::vector<size_t> later_points;
    std::vector<SE3> T_t_later;
    std::optional<SE3> T_t_tm1, T_t_t1, T_world_t;
    std::optional<size_t> frame;
  };
  explicit ScanRecordingSegmenter(std::vector<Call>* calls) : calls_(calls) {}
  std::string name() const override { return "recording"; }
  SegmenterNeeds needs() const override {
    SegmenterNeeds n;
    n.neighbour_scans = true;
    return n;
  }
  InstanceMasks segment(const cv::Mat&, const cv::Mat&, const SegmentationContext& ctx) override {
    Call c;
    c.scan_points = ctx.scan ? ctx.scan->size() : 0;
    c.previous_points = ctx.previous_scan ? ctx.previous_scan->size() : 0;
    c.next_points = ctx.next_scan ? ctx.next_scan->size() : 0;
    for (const PointCloud* later : ctx.later_scans) c.later_points.push_back(later ? later->size() : 0);
    c.T_t_later = ctx.T_t_later;
    c.T_t_tm1 = ctx.T_t_tm1;
    c.T_t_t1 = ctx.T_t_t1;
    c.T_world_t = ctx.T_world_t;
    c.frame = ctx.frame;
    calls_->push_back(c);
    return {};
  }

 private:
  std::vector<Call>* calls_;  // written from the segmentation thread, read after finish()
};

/// T_world_velo of frame i from the sequence's ground truth (camera 0 poses).
std::function<SE3(size_t)> veloGroundTruth(const std::string& seq_name, const KittiSequence& seq) {
  const SE3 Tr = seq.calibration().T_cam0_velo;
  return [gt = groundTruth(seq_name), Tr](size_t i) { return Tr.inverse() * gt.at(i) * Tr; };
}

TEST(Pipeline, GivesASegmenterThatAsksTheNeighbourScansAndTheirPoses) {
  RIW_REQUIRE_DATA("kitti-mini/sequences/01", "kitti-mini/poses/01.txt");
  std::vector<ScanRecordingSegmenter::Call> calls;
  const RunResult r = runOn("01", std::make_unique<ScanRecordingSegmenter>(&calls));
  ASSERT_EQ(calls.size(), r.keyframes.size());
  ASSERT_GE(calls.size(), 3u);
  const KittiSequence seq = KittiSequence::open(test::sharedData("kitti-mini/sequences/01"));
  const auto velo = veloGroundTruth("01", seq);
  for (size_t k = 0; k < calls.size(); ++k) {
    const size_t t = r.keyframes[k].frame;
    EXPECT_GT(calls[k].scan_points, 100000u);
    EXPECT_EQ(calls[k].frame, std::optional<size_t>(t));
    ASSERT_TRUE(calls[k].T_world_t) << "keyframe " << t;
    if (k > 0) {  // the world poses of two keyframes agree with the truth's relative pose
      const size_t s = r.keyframes[k - 1].frame;
      const SE3 relative = calls[k - 1].T_world_t->inverse() * *calls[k].T_world_t;
      EXPECT_LT(((velo(s).inverse() * velo(t)).inverse() * relative).translation().norm(), 0.3) << "keyframe " << t;
    }
    if (t + 1 < seq.size()) {
      EXPECT_GT(calls[k].next_points, 100000u) << "keyframe " << t;
    }
    if (t == 0) {
      EXPECT_EQ(calls[k].previous_points, 0u);
      continue;
    }
    EXPECT_GT(calls[k].previous_points, 100000u) << "keyframe " << t;
    ASSERT_TRUE(calls[k].T_t_tm1) << "keyframe " << t;
    // The pipeline's estimates at the keyframe's insertion: its visual tracking, before the LiDAR
    // refinement (measured up to 19 cm off on 01's highway frames, 0.4-9 cm elsewhere: the
    // segmenter refines them by ICP); constant velocity predicts the next frame. Limits 1.5x.
    const SE3 truth_prev = velo(t).inverse() * velo(t - 1);
    const double prev_error = (truth_prev.inverse() * *calls[k].T_t_tm1).translation().norm();
    std::printf("keyframe %zu: T_t_tm1 off by %.3f m\n", t, prev_error);
    EXPECT_LT(prev_error, 0.3) << "keyframe " << t;
    if (t + 1 < seq.size()) {
      ASSERT_TRUE(calls[k].T_t_t1) << "keyframe " << t;
      const SE3 truth_next = velo(t).inverse() * velo(t + 1);
      EXPECT_LT((truth_next.inverse() * *calls[k].T_t_t1).translation().norm(), 0.3) << "keyframe " << t;
    }
  }
}

TEST(Pipeline, LooksFurtherAheadForASegmenterThatNeedsScansWhenConfigured) {
  // segmentation_lookahead 3: keyframe t's request waits for frame t+3 and carries the scans of
  // t+1 (next), t+2 and t+3 (later), with poses: tracked ones for the frames tracked by then
  // (t+1, t+2), constant velocity for t+3. Near the end of the sequence, what there is.
  RIW_REQUIRE_DATA("kitti-mini/sequences/01", "kitti-mini/poses/01.txt");
  std::vector<ScanRecordingSegmenter::Call> calls;
  PipelineConfig config;
  config.segmentation_lookahead = 3;
  const RunResult r = runOn("01", std::make_unique<ScanRecordingSegmenter>(&calls), PipelineMode::kVisualLidar, config);
  ASSERT_EQ(calls.size(), r.keyframes.size());
  ASSERT_GE(calls.size(), 2u);
  const KittiSequence seq = KittiSequence::open(test::sharedData("kitti-mini/sequences/01"));
  const auto velo = veloGroundTruth("01", seq);
  for (size_t k = 0; k < calls.size(); ++k) {
    const size_t t = r.keyframes[k].frame;
    const size_t expected_later = t + 2 < seq.size() ? std::min<size_t>(2, seq.size() - t - 2) : 0;
    ASSERT_EQ(calls[k].later_points.size(), expected_later) << "keyframe " << t;
    for (size_t j = 0; j < expected_later; ++j) {
      EXPECT_EQ(calls[k].later_points[j], seq.load(t + 2 + j).scan.size()) << "keyframe " << t;
      ASSERT_EQ(calls[k].T_t_later.size(), expected_later) << "keyframe " << t;
      // Visual tracking before the LiDAR refinement, on a highway (2.5-3 m per frame): measured
      // up to 0.18 m off for a tracked frame, 0.38 m for t+3 at constant velocity; limits ~1.5x.
      const SE3 truth = velo(t).inverse() * velo(t + 2 + j);
      EXPECT_LT((truth.inverse() * calls[k].T_t_later[j]).translation().norm(), j == 0 ? 0.3 : 0.6)
          << "keyframe " << t << " +" << 2 + j;
    }
    if (t + 1 < seq.size()) {
      EXPECT_EQ(calls[k].next_points, seq.load(t + 1).scan.size()) << "keyframe " << t;
      ASSERT_TRUE(calls[k].T_t_t1) << "keyframe " << t;
      const SE3 truth = velo(t).inverse() * velo(t + 1);
      EXPECT_LT((truth.inverse() * *calls[k].T_t_t1).translation().norm(), 0.3) << "keyframe " << t;  // tracked
    }
  }
  EXPECT_EQ(PipelineConfig{}.segmentation_lookahead, 1);
}

}  // namespace
}  // namespace riw::slam
