// The union segmenter: instances of several members merged by overlap, per-point flags OR-ed,
// a failing member reported and left out, its options routed per member.
#include <riw/core/error.hpp>
#include <riw/segmentation/union_segmenter.hpp>

#include <gtest/gtest.h>

#include "test_support.hpp"

namespace riw {
namespace {

InstanceMasks rectangles(const std::vector<std::pair<cv::Rect, float>>& boxes, cv::Size size = {40, 20}) {
  InstanceMasks m;
  m.ids = cv::Mat::zeros(size, CV_16UC1);
  uint16_t id = 1;
  for (const auto& [rect, score] : boxes) {
    m.ids(rect).setTo(cv::Scalar(id));
    m.scores[id++] = score;
  }
  return m;
}

TEST(MergeInstances, JoinsOverlappingInstancesAndKeepsTheOthers) {
  // A: a 10x10 car at x 0-9 and a 4x4 one at x 30-33. B: the car again, shifted by 2 px (80 of
  // its 100 pixels shared), and a new 5x5 one at x 15-19.
  const InstanceMasks a = rectangles({{cv::Rect(0, 0, 10, 10), 0.6f}, {cv::Rect(30, 0, 4, 4), 0.9f}});
  const InstanceMasks b = rectangles({{cv::Rect(2, 0, 10, 10), 0.8f}, {cv::Rect(15, 10, 5, 5), 0.5f}});
  const InstanceMasks m = mergeInstances({a, b}, 0.5);
  ASSERT_EQ(m.scores.size(), 3u);
  const uint16_t car = m.ids.at<uint16_t>(0, 0);
  EXPECT_EQ(m.ids.at<uint16_t>(5, 11), car);  // B's extra columns joined A's car
  EXPECT_FLOAT_EQ(m.scores.at(car), 0.8f);    // the larger score
  EXPECT_EQ(cv::countNonZero(m.ids == car), 120);
  EXPECT_EQ(cv::countNonZero(m.ids == m.ids.at<uint16_t>(0, 30)), 16);
  EXPECT_EQ(cv::countNonZero(m.ids == m.ids.at<uint16_t>(12, 17)), 25);
  // A small overlap (2 of 25 pixels of the smaller) stays a separate instance.
  const InstanceMasks c = rectangles({{cv::Rect(8, 0, 5, 5), 0.4f}});
  EXPECT_EQ(mergeInstances({a, c}, 0.5).scores.size(), 3u);
  EXPECT_EQ(mergeInstances({a, c}, 0.05).scores.size(), 2u);
}

TEST(MergeInstances, OrsThePointFlagsOfTheMembersThatHaveThem) {
  InstanceMasks a, b, wrong;
  a.moving_points = {1, 0, 0, 0};
  b.moving_points = {0, 0, 1, 0};
  wrong.moving_points = {1, 1, 1};  // another scan's: ignored
  const InstanceMasks m = mergeInstances({a, b, wrong}, 0.5, 4);
  EXPECT_EQ(m.moving_points, (std::vector<uint8_t>{1, 0, 1, 0}));
  EXPECT_TRUE(m.ids.empty());
}

class ScriptedSegmenter final : public MotionSegmenter {
 public:
  ScriptedSegmenter(InstanceMasks masks, bool fail, bool scans) : masks_(std::move(masks)), fail_(fail), scans_(scans) {}
  std::string name() const override { return "scripted"; }
  SegmenterNeeds needs() const override {
    SegmenterNeeds n;
    n.neighbour_scans = scans_;
    return n;
  }
  InstanceMasks segment(const cv::Mat&, const cv::Mat&, const SegmentationContext&) override {
    if (fail_) throw Error("model file broken.pt: bad tensor");
    return masks_;
  }

 private:
  InstanceMasks masks_;
  bool fail_, scans_;
};

TEST(UnionSegmenter, AFailingMemberIsAWarningAndTheOthersStillCount) {
  std::vector<std::string> warnings;
  std::vector<UnionMember> members;
  members.push_back({"broken", std::make_unique<ScriptedSegmenter>(InstanceMasks{}, true, false)});
  members.push_back({"good", std::make_unique<ScriptedSegmenter>(rectangles({{cv::Rect(0, 0, 5, 5), 0.7f}}), false, true)});
  UnionSegmenter u(std::move(members), 0.5, [&](const std::string& w) { warnings.push_back(w); });
  EXPECT_TRUE(u.needs().neighbour_scans);  // one member needs them
  const cv::Mat image(20, 40, CV_8UC3, cv::Scalar::all(0));
  for (int k = 0; k < 3; ++k) {
    const InstanceMasks m = u.segment(image, image, {});
    EXPECT_EQ(m.scores.size(), 1u);
    EXPECT_EQ(cv::countNonZero(m.ids), 25);
  }
  ASSERT_EQ(warnings.size(), 1u);  // the same message is printed once
  EXPECT_NE(warnings[0].find("member 'broken' failed"), std::string::npos);
  EXPECT_NE(warnings[0].find("broken.pt"), std::string::npos);
  EXPECT_EQ(u.failures().at("broken"), 3u);
}

TEST(UnionSegmenter, IsCreatedFromTheRegistryWithItsMembersOptions) {
  SegmenterRegistry registry = SegmenterRegistry::withBuiltins();
  registerUnionSegmenter(registry);
  auto u = registry.create("union", {{"members", "none,oracle"}, {"oracle.splat_radius", "2"}});
  EXPECT_EQ(u->name(), "union");
  const cv::Mat image(20, 40, CV_8UC3, cv::Scalar::all(0));
  SegmentationContext ctx;
  ctx.gt_moving_mask = cv::Mat::zeros(20, 40, CV_16UC1);
  ctx.gt_moving_mask(cv::Rect(3, 3, 6, 6)).setTo(cv::Scalar(7));
  const InstanceMasks m = u->segment(image, image, ctx);  // the oracle's instance, through the union
  EXPECT_EQ(m.scores.size(), 1u);
  EXPECT_EQ(cv::countNonZero(m.ids), 36);
  EXPECT_NE(test::errorOf([&] { registry.create("union", {}); }).find("members=A,B"), std::string::npos);
  EXPECT_NE(test::errorOf([&] { registry.create("union", {{"members", "none"}, {"merge_overlap", "0.5x"}}); })
                .find("a number in [0, 1]"),
            std::string::npos);
  EXPECT_NE(test::errorOf([&] { registry.create("union", {{"members", "none,union"}}); }).find("its own member"),
            std::string::npos);
  EXPECT_NE(test::errorOf([&] { registry.create("union", {{"members", "none,nope"}}); }).find("unknown segmenter 'nope'"),
            std::string::npos);
}

}  // namespace
}  // namespace riw
