// Unit tests of the pipeline's parts: the keyframe pose graph, the keyframe queue and the fusion
// scheduler, each against hand-computed answers.
#include <riw/core/error.hpp>
#include <riw/slam/pipeline/fusion_scheduler.hpp>
#include <riw/slam/pipeline/keyframe_pose_graph.hpp>
#include <riw/slam/pipeline/keyframe_queue.hpp>

#include <gtest/gtest.h>

#include <map>
#include <set>
#include <vector>

namespace riw::slam {
namespace {

SE3 shift(double x, double y = 0, double z = 0) { return SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(x, y, z)); }
SE3 yaw(double angle, double x = 0) {
  return SE3(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix(), Eigen::Vector3d(x, 0, 0));
}
void expectNear(const SE3& a, const SE3& b, double tol = 1e-12) {
  EXPECT_LT((a.matrix() - b.matrix()).cwiseAbs().maxCoeff(), tol) << a.matrix() << "\nvs\n" << b.matrix();
}

TEST(KeyframePoseGraph, FramesFollowTheirKeyframesRefinement) {
  KeyframePoseGraph g;
  for (size_t f = 0; f < 3; ++f) g.addFrame(f);
  g.setKeyframePose(0, SE3());
  g.attach(1, 0, shift(1));
  g.attach(2, 0, yaw(0.1, 2));
  expectNear(g.pose(2), yaw(0.1, 2));
  EXPECT_FALSE(g.isKeyframe(1));
  // The LiDAR moves keyframe 0 by 0.5 m sideways: frames 1 and 2 move rigidly with it.
  const SE3 correction = g.refineKeyframe(0, shift(0, 0.5));
  expectNear(correction, shift(0, 0.5));
  expectNear(g.pose(1), shift(1, 0.5));
  expectNear(g.pose(2), shift(0, 0.5) * yaw(0.1, 2));
  const std::vector<SE3> poses = g.poses();
  ASSERT_EQ(poses.size(), 3u);
  expectNear(poses[1], shift(1, 0.5));
}

TEST(KeyframePoseGraph, RefiningAChainedKeyframeReanchorsTheFramesAfterIt) {
  // kAsync: frame 2 became the tracking reference while still hanging off keyframe 0; frame 3 was
  // tracked against keyframe 0 as well, frame 4 against frame 2.
  KeyframePoseGraph g;
  for (size_t f = 0; f < 5; ++f) g.addFrame(f);
  g.setKeyframePose(0, SE3());
  g.attach(1, 0, shift(1));
  g.attach(2, 0, shift(2));
  g.attach(3, 0, shift(3));
  g.attach(4, 2, shift(4));
  expectNear(g.pose(4), shift(4));  // a two-link chain 4 -> 2 -> 0
  const SE3 correction = g.refineKeyframe(2, shift(2.2));
  expectNear(correction, shift(0.2));
  EXPECT_TRUE(g.isKeyframe(2));
  expectNear(g.pose(1), shift(1));    // before keyframe 2: stays with keyframe 0
  expectNear(g.pose(3), shift(3.2));  // after it, tracked against keyframe 0: re-anchored to 2
  expectNear(g.pose(4), shift(4.2));  // tracked against 2: follows it
}

TEST(KeyframePoseGraph, VelocityAndPredictionFromTheLastTwoKeyframes) {
  KeyframePoseGraph g;
  EXPECT_FALSE(g.lastVelocity());
  g.addFrame(0);
  g.setKeyframePose(0, SE3());
  g.addFrame(4);
  g.setKeyframePose(4, yaw(0.4, 4));
  // exp(log(T_0^-1 T_4) / 4): a quarter of the screw motion.
  const SE3 v = *g.lastVelocity();
  expectNear(SE3::exp(v.log() * 4.0), yaw(0.4, 4), 1e-12);
  EXPECT_NEAR(v.log().tail<3>().norm(), 0.1, 1e-12);
  // Keyframe 6 predicted from 0 and 4: T_4 v^2.
  expectNear(*g.predict(6), yaw(0.4, 4) * SE3::exp(v.log() * 2.0));
  EXPECT_FALSE(g.predict(4));  // only one keyframe before frame 4
}

TEST(KeyframePoseGraph, OrderNeighboursAndErrors) {
  KeyframePoseGraph g;
  EXPECT_THROW(g.latestPosedFrame(), Error);
  g.addFrame(3);
  g.setKeyframePose(3, shift(1));
  g.addFrame(5);  // no pose yet (being processed)
  EXPECT_EQ(g.latestPosedFrame(), 3u);
  EXPECT_EQ(*g.previousFrame(5), 3u);
  EXPECT_FALSE(g.previousFrame(3));
  EXPECT_FALSE(g.previousFrame(9));
  EXPECT_THROW(g.pose(5), Error);
  EXPECT_THROW(g.attach(5, 5, SE3()), Error);
  EXPECT_EQ(g.numFrames(), 2u);
}

/// A mask source whose results the test releases by hand.
class ScriptedMasks final : public MaskSource {
 public:
  std::set<size_t> ready;
  std::vector<std::string> calls;
  std::set<size_t> cancelled;
  std::optional<SegmentationResult> poll(size_t id) override {
    calls.push_back("poll " + std::to_string(id));
    return take(id);
  }
  SegmentationResult wait(size_t id) override {
    calls.push_back("wait " + std::to_string(id));
    ready.insert(id);  // a blocking wait always ends with the result
    return *take(id);
  }
  std::optional<SegmentationResult> waitFor(size_t id, double) override {
    calls.push_back("waitFor " + std::to_string(id));
    return take(id);
  }
  void cancel(size_t id) override { cancelled.insert(id); }

 private:
  std::optional<SegmentationResult> take(size_t id) {
    if (!ready.erase(id)) return std::nullopt;
    SegmentationResult r;
    r.keyframe_id = id;
    return r;
  }
};

PendingKeyframe submitted(size_t frame, int waited = 0) {
  PendingKeyframe p;
  p.frame = frame;
  p.submitted = true;
  p.waited = waited;
  return p;
}

struct Promoted {
  std::vector<std::pair<size_t, bool>> keyframes;  // frame, had masks
  KeyframeQueue::Promote callback() {
    return [this](PendingKeyframe& p, const SegmentationResult* r) { keyframes.emplace_back(p.frame, r != nullptr); };
  }
};

TEST(KeyframeQueue, WaitPolicyTakesReadyMasksAndWaitsOnceTheLagIsReached) {
  KeyframeQueuePolicy policy;  // kWait, lag 2
  KeyframeQueue q(policy);
  ScriptedMasks masks;
  StageTimings timings;
  Promoted out;
  q.push(submitted(10, 1));
  EXPECT_FALSE(q.mayInsertKeyframe());  // kWait: one keyframe waits at a time
  EXPECT_EQ(q.promote(MaskNeed::kIfReady, &masks, timings, out.callback()), 0u);  // not ready, lag 1 < 2
  q.front().waited = 2;
  EXPECT_EQ(q.promote(MaskNeed::kIfReady, &masks, timings, out.callback()), 1u);  // lag reached: waits
  EXPECT_EQ(masks.calls, (std::vector<std::string>{"poll 10", "poll 10", "wait 10"}));
  ASSERT_EQ(out.keyframes.size(), 1u);
  EXPECT_TRUE(out.keyframes[0].second);
  EXPECT_TRUE(q.empty());
  EXPECT_TRUE(q.mayInsertKeyframe());
}

TEST(KeyframeQueue, DeterministicMasksAreNeverPolled) {
  KeyframeQueuePolicy policy;
  policy.deterministic = true;
  KeyframeQueue q(policy);
  ScriptedMasks masks;
  masks.ready.insert(10);  // ready early, but taken only at the fixed lag
  StageTimings timings;
  Promoted out;
  q.push(submitted(10, 1));
  EXPECT_EQ(q.promote(MaskNeed::kIfReady, &masks, timings, out.callback()), 0u);
  q.front().waited = 2;
  EXPECT_EQ(q.promote(MaskNeed::kIfReady, &masks, timings, out.callback()), 1u);
  EXPECT_EQ(masks.calls, (std::vector<std::string>{"wait 10"}));
}

TEST(KeyframeQueue, AsyncRefinesWithoutMasksAfterTheMaskLagAndCancelsThem) {
  KeyframeQueuePolicy policy;
  policy.wait_for_masks = false;
  policy.max_mask_lag = 5;
  KeyframeQueue q(policy);
  ScriptedMasks masks;
  StageTimings timings;
  Promoted out;
  q.push(submitted(10, 4));
  EXPECT_FALSE(q.mayInsertKeyframe());  // not yet the tracking reference
  q.back().tracker_id = 7;
  EXPECT_TRUE(q.mayInsertKeyframe());   // kAsync: it is, so another may wait behind it
  EXPECT_EQ(q.promote(MaskNeed::kNeeded, &masks, timings, out.callback()), 0u);  // waitFor timed out, lag 4
  q.front().waited = 5;
  EXPECT_EQ(q.promote(MaskNeed::kNeeded, &masks, timings, out.callback()), 1u);
  EXPECT_EQ(masks.calls, (std::vector<std::string>{"poll 10", "waitFor 10", "poll 10", "waitFor 10"}));
  EXPECT_EQ(masks.cancelled, std::set<size_t>{10});
  ASSERT_EQ(out.keyframes.size(), 1u);
  EXPECT_FALSE(out.keyframes[0].second);
}

TEST(KeyframeQueue, NowDrainsTheBacklogButStopsAtAnUnsubmittedKeyframe) {
  KeyframeQueue q(KeyframeQueuePolicy{});
  ScriptedMasks masks;
  masks.ready = {1, 2};
  StageTimings timings;
  Promoted out;
  q.push(submitted(1));
  q.push(submitted(2));
  PendingKeyframe waiting_for_next_image;
  waiting_for_next_image.frame = 3;
  q.push(waiting_for_next_image);
  EXPECT_EQ(q.promote(MaskNeed::kNow, &masks, timings, out.callback()), 2u);
  EXPECT_EQ(q.size(), 1u);
  EXPECT_EQ(q.front().frame, 3u);
  // Without a mask source every keyframe is promoted unmasked at once.
  EXPECT_EQ(q.promote(MaskNeed::kIfReady, nullptr, timings, out.callback()), 1u);
  EXPECT_EQ(out.keyframes, (std::vector<std::pair<size_t, bool>>{{1, true}, {2, true}, {3, false}}));
}

TEST(FusionScheduler, FusesEverySixMetresAndAddsRangeImagesBetween) {
  FusionScheduler s(6.0, 2.0, true);
  std::vector<FusionAction> actions;
  for (double x : {0.0, 1.0, 2.5, 4.0, 5.0, 6.0, 7.0, 9.0})
    actions.push_back(s.decide(shift(x), true));
  using A = FusionAction;
  // 0 fused; 2.5 is 2.5 from it (range image); 4.0 only 1.5 from 2.5; 5.0 2.5 from 2.5; 6.0 fused;
  // 7.0 1 m from 6; 9.0 3 m from 6.
  EXPECT_EQ(actions, (std::vector<A>{A::kFuse, A::kSkip, A::kVisibilityOnly, A::kSkip, A::kVisibilityOnly,
                                     A::kFuse, A::kSkip, A::kVisibilityOnly}));
}

TEST(FusionScheduler, UnmaskedKeyframesAreNeverFusedAndNoMapMeansNoRangeImages) {
  FusionScheduler s(6.0, 2.0, true);
  EXPECT_EQ(s.decide(shift(0), false), FusionAction::kVisibilityOnly);
  EXPECT_EQ(s.decide(shift(7), false), FusionAction::kVisibilityOnly);
  EXPECT_EQ(s.decide(shift(8), true), FusionAction::kFuse);  // nothing fused before
  FusionScheduler sink_only(6.0, 2.0, false);
  EXPECT_EQ(sink_only.decide(shift(0), true), FusionAction::kFuse);
  EXPECT_EQ(sink_only.decide(shift(3), true), FusionAction::kSkip);
  EXPECT_EQ(sink_only.decide(shift(3), false), FusionAction::kSkip);
}

}  // namespace
}  // namespace riw::slam
