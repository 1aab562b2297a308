// scoreSegmenter: any MotionSegmenter scored on labelled pairs, with hand-computed P / R / F / IoU
// for one-to-one matching, a split instance, a merged instance and a false positive.
#include <riw/core/error.hpp>
#include <riw/segmentation/segmenter_scoring.hpp>

#include <gtest/gtest.h>

#include <memory>
#include <string>

namespace riw {
namespace {

/// A 40x30 id image with the given rectangles painted in order.
cv::Mat ids(const std::vector<std::pair<cv::Rect, uint16_t>>& boxes) {
  cv::Mat m = cv::Mat::zeros(30, 40, CV_16UC1);
  for (const auto& [box, id] : boxes) m(box).setTo(id);
  return m;
}

/// Returns prepared masks in call order and records what it was given.
class ScriptedSegmenter final : public MotionSegmenter {
 public:
  explicit ScriptedSegmenter(std::vector<cv::Mat> answers) : answers_(std::move(answers)) {}
  std::string name() const override { return "scripted"; }
  InstanceMasks segment(const cv::Mat& image_t, const cv::Mat& image_t1, const SegmentationContext& ctx) override {
    seen_frames.push_back(image_t.at<cv::Vec3b>(0, 0)[0]);
    seen_next.push_back(image_t1.at<cv::Vec3b>(0, 0)[0]);
    truth_given.push_back(ctx.gt_moving_mask);
    InstanceMasks m;
    m.ids = answers_.at(calls_++);
    return m;
  }
  std::vector<int> seen_frames, seen_next;
  std::vector<cv::Mat> truth_given;

 private:
  std::vector<cv::Mat> answers_;
  size_t calls_ = 0;
};

/// Frame k's image: every pixel k (so the segmenter's view can be checked).
cv::Mat frameImage(int k) { return cv::Mat(30, 40, CV_8UC3, cv::Scalar(k, k, k)); }

struct Scenario {
  std::vector<cv::Mat> truth, predicted;
};

// A: two cars matched one-to-one (IoU 0.8 and 80/120) plus a false positive.
// B: one car split in two: the 12-wide part matches (IoU 0.6), the 8-wide part (0.4) is a false positive.
// C: two cars merged into one mask: it matches the larger (100/160), the smaller (60/160) is missed.
// D: nothing true, nothing predicted.
Scenario fourFrames() {
  Scenario s;
  s.truth = {ids({{{0, 0, 10, 10}, 1}, {{20, 0, 10, 10}, 2}}), ids({{{0, 0, 20, 10}, 5}}),
             ids({{{0, 0, 10, 10}, 1}, {{10, 0, 6, 10}, 2}}), ids({})};
  s.predicted = {ids({{{0, 0, 10, 8}, 1}, {{22, 0, 10, 10}, 2}, {{0, 20, 5, 5}, 3}}),
                 ids({{{0, 0, 12, 10}, 1}, {{12, 0, 8, 10}, 2}}), ids({{{0, 0, 16, 10}, 4}}), ids({})};
  return s;
}

ScoringInput inputOf(const Scenario& s, std::vector<std::vector<size_t>> pair_groups) {
  ScoringInput in;
  in.groups = {"all", "clear", "fog"};
  in.pair_groups = std::move(pair_groups);
  in.load = [s](size_t i) {
    return LabelledPair{frameImage(static_cast<int>(i)), frameImage(static_cast<int>(i) + 10), s.truth.at(i)};
  };
  return in;
}

ScoringOptions quiet() {
  ScoringOptions o;
  o.progress = false;
  return o;
}

TEST(SegmenterScoring, HandComputedPrecisionRecallFAndIouPerGroup) {
  const Scenario s = fourFrames();
  ScriptedSegmenter seg(s.predicted);
  // all = A, B, C, D; clear = A, D; fog = B, C.
  const auto m = scoreSegmenter(seg, inputOf(s, {{0, 1}, {0, 2}, {0, 2}, {0, 1}}), quiet());
  ASSERT_EQ(m.size(), 3u);
  // all: predicted 3 + 2 + 1 = 6, true 2 + 1 + 2 = 5, true positives 2 + 1 + 1 = 4.
  EXPECT_EQ(m[0].frames(), 4u);
  EXPECT_EQ(m[0].predictedInstances(), 6u);
  EXPECT_EQ(m[0].trueInstances(), 5u);
  EXPECT_EQ(m[0].truePositives(), 4u);
  EXPECT_NEAR(m[0].precision(), 4.0 / 6.0, 1e-12);
  EXPECT_NEAR(m[0].recall(), 4.0 / 5.0, 1e-12);
  EXPECT_NEAR(m[0].fMeasure(), 16.0 / 22.0, 1e-12);  // 2PR/(P+R) = (16/15)/(22/15)
  EXPECT_NEAR(m[0].meanIou(), (0.8 + 80.0 / 120.0 + 0.6 + 100.0 / 160.0) / 4.0, 1e-12);
  // clear (A, D): 2 of 3 predictions right, both cars found.
  EXPECT_EQ(m[1].frames(), 2u);
  EXPECT_NEAR(m[1].precision(), 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(m[1].recall(), 1.0, 1e-12);
  EXPECT_NEAR(m[1].fMeasure(), 0.8, 1e-12);
  EXPECT_NEAR(m[1].meanIou(), (0.8 + 80.0 / 120.0) / 2.0, 1e-12);
  // fog (B, C): the split and the merge: 2 of 3 predicted, 2 of 3 true.
  EXPECT_EQ(m[2].frames(), 2u);
  EXPECT_NEAR(m[2].precision(), 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(m[2].recall(), 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(m[2].fMeasure(), 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(m[2].meanIou(), (0.6 + 0.625) / 2.0, 1e-12);
  // Each pair segmented once, in order, with its own images and its truth in the context.
  EXPECT_EQ(seg.seen_frames, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(seg.seen_next, (std::vector<int>{10, 11, 12, 13}));
  for (size_t i = 0; i < 4; ++i) EXPECT_EQ(cv::countNonZero(seg.truth_given[i] != s.truth[i]), 0) << i;
}

TEST(SegmenterScoring, MatchingIsOneToOneAtIouHalf) {
  // Two predictions on the same car, both IoU >= 0.5: only one can be its match.
  Scenario s;
  s.truth = {ids({{{0, 0, 10, 10}, 1}})};
  s.predicted = {ids({{{0, 5, 10, 5}, 1}, {{0, 0, 10, 5}, 2}})};  // bottom and top half: IoU 0.5 each
  ScriptedSegmenter seg(s.predicted);
  const auto m = scoreSegmenter(seg, inputOf(s, {{0}}), quiet());
  EXPECT_EQ(m[0].truePositives(), 1u);  // IoU exactly 0.5 counts; the other half is a false positive
  EXPECT_EQ(m[0].predictedInstances(), 2u);
  EXPECT_NEAR(m[0].meanIou(), 0.5, 1e-12);
  EXPECT_EQ(m[1].frames(), 0u);  // a group without pairs stays empty
}

TEST(SegmenterScoring, TheOracleScoresPerfectly) {
  const Scenario s = fourFrames();
  auto oracle = SegmenterRegistry::withBuiltins().create("oracle");
  const auto m = scoreSegmenter(*oracle, inputOf(s, {{0}, {0}, {0}, {0}}), quiet());
  EXPECT_DOUBLE_EQ(m[0].precision(), 1.0);
  EXPECT_DOUBLE_EQ(m[0].recall(), 1.0);
  EXPECT_DOUBLE_EQ(m[0].meanIou(), 1.0);
  EXPECT_EQ(m[0].trueInstances(), 5u);
  auto none = SegmenterRegistry::withBuiltins().create("none");
  const auto z = scoreSegmenter(*none, inputOf(s, {{0}, {0}, {0}, {0}}), quiet());
  EXPECT_DOUBLE_EQ(z[0].recall(), 0.0);
  EXPECT_DOUBLE_EQ(z[0].precision(), 0.0);
}

TEST(SegmenterScoring, SeveralRulesInOnePassEqualSeparateRuns) {
  const Scenario s = fourFrames();
  const ScoringInput in = inputOf(s, {{0, 1}, {0, 2}, {0, 2}, {0, 1}});
  ScriptedSegmenter once(s.predicted);
  const auto both = scoreSegmenterUnder(once, in, {MatchRules{0.5, 0}, MatchRules{0.5, 1000}}, quiet());
  EXPECT_EQ(once.seen_frames.size(), 4u);  // each pair segmented once for both rules
  ASSERT_EQ(both.size(), 2u);
  ScriptedSegmenter again(s.predicted);
  const auto plain = scoreSegmenter(again, in, quiet());
  for (size_t g = 0; g < 3; ++g) {
    EXPECT_EQ(both[0][g].truePositives(), plain[g].truePositives()) << g;
    EXPECT_EQ(both[0][g].predictedInstances(), plain[g].predictedInstances()) << g;
    EXPECT_EQ(both[0][g].trueInstances(), plain[g].trueInstances()) << g;
  }
  // With a minimum no car reaches, every car is ignored and so is every prediction on one;
  // only frame A's blob off the cars remains, a false positive.
  EXPECT_EQ(both[1][0].trueInstances(), 0u);
  EXPECT_EQ(both[1][0].ignoredTrueInstances(), 5u);
  EXPECT_EQ(both[1][0].truePositives(), 0u);
  EXPECT_EQ(both[1][0].predictedInstances(), 1u);
  EXPECT_EQ(both[1][0].ignoredPredictions(), 5u);
  ScriptedSegmenter unused(s.predicted);
  EXPECT_THROW(scoreSegmenterUnder(unused, in, {}, quiet()), Error);
}

TEST(SegmenterScoring, RejectsBadGroupsAndWrongSizedMasks) {
  const Scenario s = fourFrames();
  ScriptedSegmenter seg(s.predicted);
  EXPECT_THROW(scoreSegmenter(seg, inputOf(s, {{3}}), quiet()), Error);
  ScriptedSegmenter wrong({cv::Mat::zeros(10, 10, CV_16UC1)});
  try {
    scoreSegmenter(wrong, inputOf(s, {{0}}), quiet());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "scripted segmenter: returned a 10x10 CV_16UC1 id image for a 40x30 frame (expected CV_16UC1)");
  }
}

}  // namespace
}  // namespace riw
