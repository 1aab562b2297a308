// KITTI point metrics: labelled points projected into the image and scored against predicted
// masks, on constructed frames with hand-computed counts.
#include <riw/core/error.hpp>
#include <riw/segmentation/kitti_point_metrics.hpp>

#include <gtest/gtest.h>

namespace riw {
namespace {

/// Adds n points at `pixel`, all moving with `label` (a full SemanticKITTI label) or all static.
void addPoints(std::vector<ProjectedLabel>& points, size_t n, cv::Point pixel, uint32_t moving_label = 0) {
  for (size_t i = 0; i < n; ++i) points.push_back({pixel, moving_label != 0, moving_label});
}

/// 20x10 image; masks 1 (x 0-4, y 0-4), 2 (x 10-14, y 0-4), 3 (x 15-19, y 5-9), 4 (x 0-4, y 5-9).
cv::Mat fourMasks() {
  cv::Mat ids = cv::Mat::zeros(10, 20, CV_16UC1);
  ids(cv::Rect(0, 0, 5, 5)).setTo(1);
  ids(cv::Rect(10, 0, 5, 5)).setTo(2);
  ids(cv::Rect(15, 5, 5, 5)).setTo(3);
  ids(cv::Rect(0, 5, 5, 5)).setTo(4);
  return ids;
}

TEST(KittiPointMetrics, CountsAHandBuiltFrame) {
  const uint32_t car_a = makeLabel(252, 7), car_b = makeLabel(252, 8), truck = makeLabel(258, 7);
  std::vector<ProjectedLabel> points;
  addPoints(points, 20, {1, 1}, car_a);   // car A: 20 of 30 points in mask 1 -> found (2/3 >= 1/2)
  addPoints(points, 10, {7, 7}, car_a);   //         10 outside every mask
  addPoints(points, 10, {2, 2}, car_b);   // car B: 10 in mask 1, 10 in mask 2, 4 outside ->
  addPoints(points, 10, {11, 1}, car_b);  //         no mask holds half of it: missed
  addPoints(points, 4, {7, 2}, car_b);
  addPoints(points, 10, {12, 3}, truck);  // same instance id, other class: its own instance, too small to score
  addPoints(points, 25, {16, 6});         // mask 3: 25 static, nothing moving -> a false instance
  addPoints(points, 19, {1, 6});          // mask 4: 19 static, below 20 -> not counted
  addPoints(points, 5, {3, 3});           // static inside mask 1
  addPoints(points, 50, {8, 8});          // static outside every mask
  points.push_back({{-1, 0}, true, car_a});  // outside the image: ignored
  points.push_back({{20, 0}, false, 0});
  points.push_back({{0, 10}, false, 0});

  const PointMetricCounts c = countPointMetrics(fourMasks(), points);
  EXPECT_EQ(c.frames, 1u);
  EXPECT_EQ(c.moving_points, 64u);        // 30 + 24 + 10
  EXPECT_EQ(c.moving_in_masks, 50u);      // 20 + 20 + 10
  EXPECT_EQ(c.labelled_in_masks, 99u);    // 50 moving + 25 + 19 + 5 static
  EXPECT_EQ(c.instances, 2u);             // A and B (the truck has 10 < 20 points)
  EXPECT_EQ(c.instances_found, 1u);
  EXPECT_EQ(c.false_instances, 1u);
  EXPECT_DOUBLE_EQ(c.pointPrecision(), 50.0 / 99.0);
  EXPECT_DOUBLE_EQ(c.pointRecall(), 50.0 / 64.0);
  EXPECT_DOUBLE_EQ(c.instanceRecall(), 0.5);
  EXPECT_DOUBLE_EQ(c.falseInstancesPerFrame(), 1.0);

  // A second frame with no prediction: a 20-point car missed, static points change nothing.
  std::vector<ProjectedLabel> second;
  addPoints(second, 20, {5, 5}, car_a);
  addPoints(second, 20, {6, 6});
  PointMetricCounts total = c;
  total += countPointMetrics(cv::Mat::zeros(10, 20, CV_16UC1), second);
  EXPECT_EQ(total.frames, 2u);
  EXPECT_EQ(total.moving_points, 84u);
  EXPECT_EQ(total.instances, 3u);
  EXPECT_EQ(total.instances_found, 1u);
  EXPECT_DOUBLE_EQ(total.pointPrecision(), 50.0 / 99.0);
  EXPECT_DOUBLE_EQ(total.pointRecall(), 50.0 / 84.0);
  EXPECT_DOUBLE_EQ(total.instanceRecall(), 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(total.falseInstancesPerFrame(), 0.5);
}

TEST(KittiPointMetrics, ThresholdsAreInclusive) {
  std::vector<ProjectedLabel> points;
  addPoints(points, 10, {1, 1}, makeLabel(252, 1));  // exactly 20 points, exactly half in mask 1
  addPoints(points, 10, {7, 7}, makeLabel(252, 1));
  addPoints(points, 20, {16, 6});                    // exactly 20 static points in mask 3
  const PointMetricCounts c = countPointMetrics(fourMasks(), points);
  EXPECT_EQ(c.instances, 1u);
  EXPECT_EQ(c.instances_found, 1u);
  EXPECT_EQ(c.false_instances, 1u);
  PointMetricConfig strict;
  strict.min_instance_points = 21;
  strict.min_false_points = 21;
  const PointMetricCounts s = countPointMetrics(fourMasks(), points, strict);
  EXPECT_EQ(s.instances, 0u);
  EXPECT_EQ(s.false_instances, 0u);
}

TEST(KittiPointMetrics, UndefinedRatiosFollowInstanceMetrics) {
  const cv::Mat none = cv::Mat::zeros(10, 20, CV_16UC1);
  const PointMetricCounts empty = countPointMetrics(none, {});
  EXPECT_DOUBLE_EQ(empty.pointPrecision(), 1.0);  // nothing predicted, nothing true
  EXPECT_DOUBLE_EQ(empty.pointRecall(), 1.0);
  EXPECT_DOUBLE_EQ(empty.instanceRecall(), 1.0);
  EXPECT_DOUBLE_EQ(empty.falseInstancesPerFrame(), 0.0);
  std::vector<ProjectedLabel> static_only;
  addPoints(static_only, 3, {1, 1});
  const PointMetricCounts wrong = countPointMetrics(fourMasks(), static_only);  // masks on static points only
  EXPECT_DOUBLE_EQ(wrong.pointPrecision(), 0.0);
  EXPECT_DOUBLE_EQ(wrong.pointRecall(), 0.0);
  EXPECT_DOUBLE_EQ(wrong.instanceRecall(), 0.0);
  EXPECT_DOUBLE_EQ(PointMetricCounts{}.falseInstancesPerFrame(), 0.0);
  EXPECT_THROW(countPointMetrics(cv::Mat(), {}), Error);
  EXPECT_THROW(countPointMetrics(cv::Mat::zeros(10, 20, CV_8UC1), {}), Error);
}

TEST(KittiPointMetrics, ProjectsLabelledPointsInFrontOfTheCameraInsideTheImage) {
  // Camera 2 = camera 0 with f = 100, c = (50, 40); velodyne x forward, y left, z up.
  KittiCalibration calib;
  for (Matrix34d& p : calib.P) p << 100, 0, 50, 0, 0, 100, 40, 0, 0, 0, 1, 0;
  Eigen::Matrix3d R;
  R << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  calib.T_cam0_velo = SE3(R, Eigen::Vector3d::Zero());
  PointCloud scan;
  auto add = [&](float x, float y, float z, uint32_t label) {
    scan.push(Eigen::Vector3f(x, y, z), 0.f);
    scan.label.push_back(label);
  };
  add(10, 0, 0, makeLabel(40, 0));     // road straight ahead -> (50, 40), static
  add(10, 1, -0.5f, makeLabel(252, 3));  // moving car 1 m left, 0.5 m down -> (40, 45)
  add(10, 0, 0, makeLabel(0, 0));      // unlabeled: no ground truth
  add(10, 0, 0, makeLabel(1, 0));      // outlier: no ground truth
  add(-10, 0, 0, makeLabel(252, 3));   // behind the camera
  add(10, -6, 0, makeLabel(40, 0));    // u = 110: right of a 100-wide image
  add(2, 0, 0.85f, makeLabel(50, 0));  // v = 40 - 42.5 = -2.5 -> above the image
  const std::vector<ProjectedLabel> p = projectLabels(scan, calib, cv::Size(100, 80));
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0].pixel, cv::Point(50, 40));
  EXPECT_FALSE(p[0].moving);
  EXPECT_EQ(p[0].instance, 0u);
  EXPECT_EQ(p[1].pixel, cv::Point(40, 45));
  EXPECT_TRUE(p[1].moving);
  EXPECT_EQ(p[1].instance, makeLabel(252, 3));
  scan.label.clear();
  EXPECT_TRUE(projectLabels(scan, calib, cv::Size(100, 80)).empty());
}

}  // namespace
}  // namespace riw
