// Masks cut to the LiDAR object they cover, on constructed scenes (the box caster and a camera at
// the LiDAR): a blob over a car, the road before it and the wall behind it keeps the car's
// returns and loses the others; a mask over part of a car grows to the whole car; a mask on the
// road, flat or sloped, is dropped; a mask without returns stays; two overlapping masks, bad input.
#include <riw/core/error.hpp>
#include <riw/lidar_motion/mask_refinement.hpp>

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "forward_camera.hpp"
#include "slam/box_scene.hpp"

namespace riw::lidar_motion {
namespace {

using slam::box_scene::Box;
using slam::box_scene::castScan;

const Eigen::Vector3f kSensorHeight(0.f, 0.f, 1.73f);
// A car body from 0.3 m up (its wheels, ground to the classification, are left out here).
const Box kCar{{8.f, -1.f, 0.3f}, {12.f, 1.f, 1.5f}};
const Box kWall{{20.f, -10.f, 0.f}, {20.5f, 10.f, 4.f}};
const cv::Size kImage(640, 240);

/// The camera of the 640 x 240 test images (f = 300 px).
KittiCalibration forwardCamera() { return ::riw::test::forwardCamera(300, 320, 120); }

std::optional<cv::Point> pixelOf(const KittiCalibration& calib, const Eigen::Vector3f& p) {
  if (p.x() < 1.f) return std::nullopt;
  const auto uv = calib.projectVelodyne(2, p.cast<double>());
  const cv::Point px(static_cast<int>(std::lround(uv->x())), static_cast<int>(std::lround(uv->y())));
  if (px.x < 0 || px.y < 0 || px.x >= kImage.width || px.y >= kImage.height) return std::nullopt;
  return px;
}

/// Returns of the scan that project into the image, split by what they hit, and how many of
/// each an id image holds.
struct Tally {
  size_t on_box = 0, on_box_in_mask = 0, other_in_mask = 0;
};
Tally tally(const PointCloud& scan, const KittiCalibration& calib, const Box& box, const cv::Mat& ids, uint16_t id) {
  Tally t;
  for (const Eigen::Vector3f& p : scan.xyz) {
    const auto px = pixelOf(calib, p);
    if (!px) continue;
    const bool on_box = box.contains(p + kSensorHeight, 0.01f);
    const bool in_mask = ids.at<uint16_t>(*px) == id;
    t.on_box += on_box;
    t.on_box_in_mask += on_box && in_mask;
    t.other_in_mask += !on_box && in_mask;
  }
  return t;
}

/// The image box of the box's returns, grown by `pad` px.
cv::Rect imageBox(const PointCloud& scan, const KittiCalibration& calib, const Box& box, int pad) {
  std::vector<cv::Point> pixels;
  for (const Eigen::Vector3f& p : scan.xyz)
    if (const auto px = pixelOf(calib, p); px && box.contains(p + kSensorHeight, 0.01f)) pixels.push_back(*px);
  const cv::Rect r = cv::boundingRect(pixels);
  return cv::Rect(r.x - pad, r.y - pad, r.width + 2 * pad, r.height + 2 * pad) & cv::Rect({}, kImage);
}

InstanceMasks oneMask(const cv::Rect& region, uint16_t id = 1, float score = 0.8f) {
  InstanceMasks m;
  m.ids = cv::Mat::zeros(kImage, CV_16UC1);
  m.ids(region).setTo(id);
  m.scores[id] = score;
  return m;
}

TEST(MaskRefinement, ABlobOverACarKeepsTheCarAndLosesTheRoadAndTheWall) {
  const KittiCalibration calib = forwardCamera();
  const PointCloud scan = castScan(0.f, {kCar, kWall});
  // The blob reaches 25 px around the car: onto the road below and the wall behind.
  const InstanceMasks blob = oneMask(imageBox(scan, calib, kCar, 25));
  const Tally before = tally(scan, calib, kCar, blob.ids, 1);
  ASSERT_GT(before.on_box, 200u);
  ASSERT_EQ(before.on_box_in_mask, before.on_box);
  ASSERT_GT(before.other_in_mask, 200u);  // road and wall returns the network's blob would strip

  MaskRefinementCounts counts;
  const InstanceMasks refined = refineMasksWithScan(blob, scan, calib, {}, &counts);
  const Tally after = tally(scan, calib, kCar, refined.ids, 1);
  // Every return on the car stays; of the others, only road returns seen under the body's lower
  // edge may share its pixels.
  EXPECT_EQ(after.on_box_in_mask, before.on_box);
  EXPECT_LT(after.other_in_mask, before.other_in_mask / 20);
  EXPECT_EQ(counts.instances, 1u);
  EXPECT_EQ(counts.cut, 1u);
  EXPECT_EQ(counts.grown, 1u);  // the mask held the whole car
  EXPECT_FLOAT_EQ(refined.scores.at(1), 0.8f);
}

TEST(MaskRefinement, TheObjectIsTheClusterTheMaskHoldsMostOfNotTheWallItSpillsOnto) {
  const KittiCalibration calib = forwardCamera();
  // A small far car 2 m before a 40 m wall; the blob's margin puts more wall than car in it.
  const Box far_car{{16.f, -0.8f, 0.3f}, {19.f, 0.8f, 1.4f}};
  const Box wall{{21.f, -20.f, 0.f}, {21.5f, 20.f, 3.f}};
  const PointCloud scan = castScan(0.f, {far_car, wall});
  const InstanceMasks blob = oneMask(imageBox(scan, calib, far_car, 30));
  const Tally before = tally(scan, calib, far_car, blob.ids, 1);
  const Tally wall_before = tally(scan, calib, wall, blob.ids, 1);
  ASSERT_GT(wall_before.on_box_in_mask, before.on_box_in_mask);  // the wall has more returns in it
  const InstanceMasks refined = refineMasksWithScan(blob, scan, calib);
  EXPECT_EQ(tally(scan, calib, far_car, refined.ids, 1).on_box_in_mask, before.on_box);
  // Wall returns stay only where the car's nearer returns cover them (a return's footprint
  // reaches 1 px sideways and 3 px up and down): along the car's outline.
  EXPECT_LT(tally(scan, calib, wall, refined.ids, 1).on_box_in_mask, wall_before.on_box_in_mask / 10)
      << wall_before.on_box_in_mask;
}

TEST(MaskRefinement, AMaskOverPartOfACarGrowsToTheWholeCar) {
  const KittiCalibration calib = forwardCamera();
  const PointCloud scan = castScan(0.f, {kCar, kWall});
  cv::Rect car = imageBox(scan, calib, kCar, 0);
  car.width = car.width * 6 / 10;  // the left 60 %
  const InstanceMasks part = oneMask(car);
  const Tally before = tally(scan, calib, kCar, part.ids, 1);
  ASSERT_LT(before.on_box_in_mask, before.on_box * 7 / 10);
  ASSERT_GT(before.on_box_in_mask, before.on_box / 2);

  MaskRefinementCounts counts;
  const Tally after = tally(scan, calib, kCar, refineMasksWithScan(part, scan, calib, {}, &counts).ids, 1);
  EXPECT_EQ(after.on_box_in_mask, before.on_box);
  EXPECT_EQ(counts.grown, 1u);

  // Below grow_share of the car in the mask, the mask is only cut.
  MaskRefinementConfig strict;
  strict.grow_share = 0.9;
  const Tally cut = tally(scan, calib, kCar, refineMasksWithScan(part, scan, calib, strict, &counts).ids, 1);
  EXPECT_EQ(cut.on_box_in_mask, before.on_box_in_mask);
  EXPECT_EQ(counts.grown, 0u);
  EXPECT_EQ(counts.cut, 1u);
}

TEST(MaskRefinement, AMaskOnTheRoadIsDroppedAndOneWithoutReturnsStays) {
  const KittiCalibration calib = forwardCamera();
  const PointCloud scan = castScan(0.f, {kCar, kWall});
  // Rows 200-230 see the road 4.7-6.5 m ahead (f = 300, 1.73 m high); rows 0-20 see the sky.
  InstanceMasks masks = oneMask(cv::Rect(100, 200, 200, 30), 1, 0.6f);
  masks.ids(cv::Rect(500, 0, 100, 20)).setTo(2);
  masks.scores[2] = 0.5f;
  MaskRefinementCounts counts;
  const InstanceMasks refined = refineMasksWithScan(masks, scan, calib, {}, &counts);
  EXPECT_EQ(counts.dropped, 1u);
  EXPECT_EQ(counts.unsupported, 1u);
  EXPECT_EQ(refined.scores.count(1), 0u);
  EXPECT_EQ(cv::countNonZero(refined.ids == 1), 0);
  EXPECT_EQ(cv::countNonZero(refined.ids == 2), 100 * 20);
  EXPECT_FLOAT_EQ(refined.scores.at(2), 0.5f);
}

/// The road z = 0 before x = 6 m and a 15 % ramp after it, from a sensor 1.73 m above the road.
PointCloud castRamp() {
  const float slope = 0.15f, x0 = 6.f, h = 1.73f;
  PointCloud scan;
  for (int beam = 0; beam < 64; ++beam) {
    const float el = static_cast<float>((2.0 - beam * 26.8 / 63) * M_PI / 180);
    for (float az = -45.f; az < 45.f; az += 0.17f) {
      const float a = static_cast<float>(az * M_PI / 180);
      const Eigen::Vector3f d(std::cos(el) * std::cos(a), std::cos(el) * std::sin(a), std::sin(el));
      float t = d.z() < 0.f ? -h / d.z() : std::numeric_limits<float>::infinity();
      if (!std::isfinite(t) || t * d.x() > x0) t = (-slope * x0 - h) / (d.z() - slope * d.x());  // h + t dz = s (t dx - x0)
      if (t > 0.f && t < 60.f) scan.push(t * d, 1.f);
    }
  }
  return scan;
}

TEST(MaskRefinement, AMaskOnARampThatIsNotGroundIsDroppedAsRoad) {
  const KittiCalibration calib = forwardCamera();
  const PointCloud scan = castRamp();
  // Rows 125-150 see the ramp 11-16 m ahead, 0.75-1.5 m above the road before it: higher than
  // the ground classification accepts (1 m below the sensor), and its beams 0.7 m apart connect.
  const InstanceMasks masks = oneMask(cv::Rect(220, 125, 200, 25));
  const std::vector<uint8_t> ground = slam::classifyGround(scan, MaskRefinementConfig{}.ground);
  size_t in_mask = 0, not_ground = 0;
  for (size_t i = 0; i < scan.size(); ++i)
    if (const auto px = pixelOf(calib, scan.xyz[i]); px && masks.ids.at<uint16_t>(*px)) ++in_mask, not_ground += !ground[i];
  ASSERT_GT(in_mask, 100u);
  ASSERT_GT(not_ground, in_mask / 2);  // the classification alone would leave the ramp an object
  MaskRefinementCounts counts;
  EXPECT_EQ(refineMasksWithScan(masks, scan, calib, {}, &counts).scores.size(), 0u);
  EXPECT_EQ(counts.dropped, 1u);
}

TEST(MaskRefinement, WhereTwoMasksClaimAPixelTheHigherScoreKeepsIt) {
  const KittiCalibration calib = forwardCamera();
  const PointCloud scan = castScan(0.f, {kCar, kWall});
  const cv::Rect car = imageBox(scan, calib, kCar, 5);
  InstanceMasks masks = oneMask(car, 1, 0.4f);
  cv::Rect right = car;
  right.x += car.width * 7 / 10, right.width -= car.width * 7 / 10;
  masks.ids(right).setTo(2);  // 1 holds the left 70 % of the car, 2 the rest
  masks.scores[2] = 0.9f;
  const Tally held_by_two = tally(scan, calib, kCar, masks.ids, 2);
  ASSERT_GT(held_by_two.on_box_in_mask, 20u);
  MaskRefinementCounts counts;
  const InstanceMasks refined = refineMasksWithScan(masks, scan, calib, {}, &counts);
  const Tally one = tally(scan, calib, kCar, refined.ids, 1), two = tally(scan, calib, kCar, refined.ids, 2);
  // 1 grows over the whole car, 2 is only cut; 2 is drawn last and keeps its part.
  EXPECT_EQ(counts.cut, 2u);
  EXPECT_EQ(counts.grown, 1u);
  EXPECT_EQ(two.on_box_in_mask, held_by_two.on_box_in_mask);
  EXPECT_EQ(one.on_box_in_mask + two.on_box_in_mask, one.on_box);
  EXPECT_EQ(refined.scores.size(), 2u);
}

TEST(MaskRefinement, EmptyMasksPassAndAWrongTypeThrows) {
  const KittiCalibration calib = forwardCamera();
  const PointCloud scan = castScan(0.f, {kCar});
  InstanceMasks none;
  none.moving_points.assign(scan.size(), 0);
  const InstanceMasks out = refineMasksWithScan(none, scan, calib);
  EXPECT_TRUE(out.ids.empty());
  EXPECT_EQ(out.moving_points.size(), scan.size());
  InstanceMasks bad;
  bad.ids = cv::Mat::zeros(kImage, CV_8UC1);
  bad.scores[1] = 1.f;
  EXPECT_THROW(refineMasksWithScan(bad, scan, calib), Error);
  MaskRefinementConfig camera5;
  camera5.camera = 5;
  EXPECT_THROW(refineMasksWithScan(oneMask(cv::Rect(10, 10, 20, 20)), scan, calib, camera5), Error);
  // A scan of only non-finite points leaves the masks as they are.
  PointCloud nan_scan;
  nan_scan.push(Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()), 0.f);
  const InstanceMasks mask = oneMask(cv::Rect(10, 10, 20, 20));
  EXPECT_EQ(cv::countNonZero(refineMasksWithScan(mask, nan_scan, calib).ids == 1), 400);
}

}  // namespace
}  // namespace riw::lidar_motion
