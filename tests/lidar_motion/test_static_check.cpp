// The static check on constructed scenes (the map-cleaning tests' box caster): a parked car the
// ego car passes stands still against t-1 and t+1, a car moving at 0.3 m per frame or more does
// not, a lone wall proves nothing (a shift along it is not observable), and masks of objects
// that stand still are dropped; a mask on a structure larger than a car stays only where the
// neighbours see through it; the neighbours' poses are found without any prediction.
#include <riw/lidar_motion/static_check.hpp>

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <deque>
#include <functional>

#include "forward_camera.hpp"
#include "slam/box_scene.hpp"

namespace riw::lidar_motion {
namespace {

using slam::box_scene::Box;
using slam::box_scene::castScan;
using slam::box_scene::pointsOnBox;
using slam::box_scene::poseAt;

Box carAt(float x, float y) { return {{x, y, 0.f}, {x + 4.f, y + 2.f, 1.5f}}; }

/// Scan t at x = 0 and its neighbours t-1, t+1 with the ego car at ego_speed per frame, the
/// boxes of each frame from `boxes(dt)`, at their true poses.
struct Frames {
  PointCloud t;
  std::deque<PointCloud> scans;
  std::deque<LazyColumnIndex> indices;
  std::vector<NeighbourScan> neighbours;
};

Frames frames(float ego_speed, const std::function<std::vector<Box>(int)>& boxes, const std::vector<int>& dts = {-1, 1}) {
  Frames f;
  f.t = castScan(0.f, boxes(0));
  for (int dt : dts) {
    const float x = ego_speed * static_cast<float>(dt);
    const PointCloud& scan = f.scans.emplace_back(castScan(x, boxes(dt)));
    f.neighbours.push_back({&scan, poseAt(x).inverse() * poseAt(0.f), static_cast<double>(dt), nullptr,
                            &f.indices.emplace_back(scan)});
  }
  return f;
}

TEST(StaticCheck, AParkedCarStandsStillAMovingOneDoesNot) {
  // Passed at 1 m per frame, seen from behind and from its side.
  const Frames parked = frames(1.f, [](int) { return std::vector<Box>{carAt(8.f, 3.f)}; });
  const std::vector<uint32_t> car = pointsOnBox(parked.t, carAt(8.f, 3.f));
  ASSERT_GT(car.size(), 200u);
  const StaticCheckConfig config;
  EXPECT_TRUE(standsStill(parked.t, car, parked.neighbours, config));
  // The same car driving at 0.3 m per frame (3 m/s) and at 1.6 m per frame beside the ego car.
  for (float speed : {0.3f, 1.6f}) {
    const Frames moving = frames(1.f, [&](int dt) { return std::vector<Box>{carAt(8.f + speed * dt, 3.f)}; });
    EXPECT_FALSE(standsStill(moving.t, pointsOnBox(moving.t, carAt(8.f, 3.f)), moving.neighbours, config)) << speed;
  }
  // Creeping at 5 cm per frame is within max_speed (8 cm) against t-1 and t+1, but 0.5 m off
  // against t-10 (max_shift 0.15 m); a parked car stays put against every one.
  const auto creeping_car = [](int dt) { return std::vector<Box>{carAt(8.f + 0.05f * dt, 3.f)}; };
  const Frames creeping = frames(1.f, creeping_car);
  EXPECT_TRUE(standsStill(creeping.t, pointsOnBox(creeping.t, carAt(8.f, 3.f)), creeping.neighbours, config));
  const Frames creeping_far = frames(1.f, creeping_car, {-1, 1, -3, -6, -10});
  EXPECT_FALSE(standsStill(creeping_far.t, pointsOnBox(creeping_far.t, carAt(8.f, 3.f)), creeping_far.neighbours, config));
  const Frames parked_far = frames(1.f, [](int) { return std::vector<Box>{carAt(8.f, 3.f)}; }, {-1, 1, -3, -6, -10});
  EXPECT_TRUE(standsStill(parked_far.t, car, parked_far.neighbours, config));
  // One neighbour is not enough (min_fits 2), nor a cluster of fewer than 60 points.
  EXPECT_FALSE(standsStill(parked.t, car, {parked.neighbours[0]}, config));
  EXPECT_FALSE(standsStill(parked.t, std::vector<uint32_t>(car.begin(), car.begin() + 59), parked.neighbours, config));
}

TEST(StaticCheck, ALoneWallProvesNothing) {
  // A wall along the road from behind the ego car to 14 m ahead (1.5 m high, no end in view)
  // fits in place against both neighbours, but a shift along it would too: its smallest normal
  // moment is ~0.
  const Box wall{{-6.f, 3.f, 0.f}, {14.f, 3.1f, 1.5f}};
  const Frames f = frames(1.f, [&](int) { return std::vector<Box>{wall}; });
  const std::vector<uint32_t> points = pointsOnBox(f.t, wall);
  ASSERT_GT(points.size(), 100u);
  const Eigen::Matrix2d m = horizontalNormalMoments(f.t, points);
  EXPECT_LT(std::min(m(0, 0), m(1, 1)), 0.05);
  EXPECT_NEAR(m.trace(), 1.0, 0.05);  // the normals are horizontal
  EXPECT_NEAR(shiftObservability(f.t, points, Eigen::Vector2f(0.f, 1.f)), m(1, 1), 1e-9);
  EXPECT_FALSE(standsStill(f.t, points, f.neighbours, StaticCheckConfig{}));
}

TEST(StaticCheck, DropsTheMasksOfObjectsThatStandStill) {
  // A parked car and one overtaking at 1.6 m per frame, each with a mask.
  const Frames f = frames(1.f, [](int dt) { return std::vector<Box>{carAt(8.f, 3.f), carAt(8.f + 1.6f * dt, -5.f)}; });
  InstanceMasks masks;
  masks.ids = cv::Mat::zeros(20, 40, CV_16UC1);
  masks.ids(cv::Rect(0, 0, 10, 10)).setTo(1);
  masks.ids(cv::Rect(20, 0, 10, 10)).setTo(2);
  masks.scores = {{1, 0.9f}, {2, 0.8f}};
  const MaskObjects objects = {{1, pointsOnBox(f.t, carAt(8.f, 3.f))}, {2, pointsOnBox(f.t, carAt(8.f, -5.f))}};
  StaticCheckCounts counts;
  const KittiCalibration calib = test::forwardCamera(300, 20, 10);
  const InstanceMasks out = dropStaticMasks(masks, objects, f.t, calib, f.neighbours, {}, &counts);
  EXPECT_EQ(counts.judged, 2u);
  EXPECT_EQ(counts.structures, 0u);
  EXPECT_EQ(counts.dropped, 1u);
  EXPECT_EQ(out.scores, (std::map<uint16_t, float>{{2, 0.8f}}));
  EXPECT_EQ(cv::countNonZero(out.ids == 1), 0);
  EXPECT_EQ(cv::countNonZero(out.ids == 2), 100);
  // Without neighbours nothing is judged.
  const InstanceMasks unjudged = dropStaticMasks(masks, objects, f.t, calib, {}, {}, &counts);
  EXPECT_EQ(counts.judged, 0u);
  EXPECT_EQ(unjudged.scores, masks.scores);
}

/// Instance `id` drawn on the pixels of `points` (3 x 3 px each) in a 640 x 240 image.
void drawMask(cv::Mat& ids, const PointCloud& scan, const std::vector<uint32_t>& points, const KittiCalibration& calib,
              uint16_t id) {
  for (uint32_t i : points)
    if (const auto px = calib.projectVelodyne(2, scan.xyz[i].cast<double>()))
      cv::rectangle(ids, cv::Rect(static_cast<int>(px->x()) - 1, static_cast<int>(px->y()) - 1, 3, 3), cv::Scalar(id), cv::FILLED);
}

TEST(StaticCheck, AMaskOnAStructureLargerThanACarStaysOnlyWhereTheNeighboursSeeThroughIt) {
  // A wall along the road from behind the ego car to 14 m ahead, and a car against it (one
  // cluster, 20 m long) overtaking at 1.6 m per frame; the ego car drives at 1 m per frame.
  const Box wall{{-6.f, 3.f, 0.f}, {14.f, 3.1f, 1.5f}};
  const auto car = [](int dt) { return Box{{8.f + 1.6f * dt, 1.0f, 0.f}, {12.f + 1.6f * dt, 2.9f, 1.5f}}; };
  const Frames f = frames(1.f, [&](int dt) { return std::vector<Box>{wall, car(dt)}; });
  const KittiCalibration calib = test::forwardCamera(300, 320, 120);
  const std::vector<uint32_t> on_car = pointsOnBox(f.t, car(0));
  std::vector<uint32_t> on_wall;
  for (uint32_t i : pointsOnBox(f.t, wall))
    if (f.t.xyz[i].x() < 7.f) on_wall.push_back(i);  // the wall's stretch before the car
  ASSERT_GT(on_car.size(), 100u);
  ASSERT_GT(on_wall.size(), 100u);
  std::vector<uint32_t> cluster = on_car;
  cluster.insert(cluster.end(), on_wall.begin(), on_wall.end());
  const StaticCheckConfig config;
  ASSERT_TRUE(largerThanACar(f.t, cluster, config));
  EXPECT_FALSE(largerThanACar(f.t, on_car, config));
  EXPECT_TRUE(seenMoving(f.t, on_car, f.neighbours, config));
  EXPECT_FALSE(seenMoving(f.t, on_wall, f.neighbours, config));
  // Mask 1 on the car's pixels, mask 2 on the wall's, both cut to the one cluster.
  InstanceMasks masks;
  masks.ids = cv::Mat::zeros(240, 640, CV_16UC1);
  drawMask(masks.ids, f.t, on_car, calib, 1);
  drawMask(masks.ids, f.t, on_wall, calib, 2);
  masks.scores = {{1, 0.9f}, {2, 0.8f}};
  StaticCheckCounts counts;
  const InstanceMasks out = dropStaticMasks(masks, {{1, cluster}, {2, cluster}}, f.t, calib, f.neighbours, config, &counts);
  EXPECT_EQ(counts.judged, 2u);
  EXPECT_EQ(counts.structures, 2u);
  EXPECT_EQ(counts.dropped, 1u);
  EXPECT_EQ(out.scores, (std::map<uint16_t, float>{{1, 0.9f}}));
  EXPECT_EQ(cv::countNonZero(out.ids == 2), 0);
}

TEST(StaticCheck, ContextNeighboursFindTheirPosesWithoutAPrediction) {
  // A street passed at 1.2 m per frame; the context gives no pose of t-1 or t+1.
  const std::vector<Box> street = slam::box_scene::street();
  const PointCloud t = castScan(0.f, street), previous = castScan(-1.2f, street), next = castScan(1.2f, street);
  SegmentationContext ctx;
  ctx.scan = &t;
  ctx.previous_scan = &previous;
  ctx.next_scan = &next;
  ContextNeighbours source;
  const std::vector<NeighbourScan>& n = source.of(ctx);
  ASSERT_EQ(n.size(), 2u);
  EXPECT_EQ(n[0].dt, 1.0);
  EXPECT_EQ(n[1].dt, -1.0);
  EXPECT_NEAR(n[0].T_other_t.translation().x(), -1.2, 0.03);  // T_t1_t: scan t lies 1.2 m behind
  EXPECT_NEAR(n[1].T_other_t.translation().x(), 1.2, 0.03);
  EXPECT_LT(n[0].T_other_t.translation().tail<2>().norm(), 0.03);
  ASSERT_NE(n[0].index, nullptr);
  ASSERT_NE(n[0].nearest, nullptr);
  EXPECT_EQ(&n[0].index->get(), &n[0].index->get());  // built once
  // A context with no neighbour scan gives none.
  SegmentationContext alone;
  alone.scan = &t;
  EXPECT_TRUE(source.of(alone).empty());
}

TEST(StaticCheck, ContextNeighboursKeepEarlierScansAsFarNeighbours) {
  // Frames 0..12 of a street passed at 1 m per frame, with indices and world poses: frame 12's
  // neighbours are t+1, t-1, then the kept frames 9, 6 and 2 (t - 3, t - 6, t - 10).
  const std::vector<Box> street = slam::box_scene::street();
  std::vector<PointCloud> scans;
  for (int i = 0; i <= 13; ++i) scans.push_back(castScan(static_cast<float>(i), street));
  ContextNeighbours source;
  std::vector<NeighbourScan> last;
  for (size_t i = 1; i <= 12; ++i) {
    SegmentationContext ctx;
    ctx.scan = &scans[i];
    ctx.previous_scan = &scans[i - 1];
    ctx.next_scan = &scans[i + 1];
    ctx.frame = i;
    ctx.T_world_t = poseAt(static_cast<float>(i));
    last = source.of(ctx);
  }
  ASSERT_EQ(last.size(), 5u);
  EXPECT_EQ(last[2].dt, -3.0);
  EXPECT_EQ(last[3].dt, -6.0);
  EXPECT_EQ(last[4].dt, -10.0);
  EXPECT_EQ(last[4].scan->size(), scans[2].size());
  EXPECT_NEAR(last[4].T_other_t.translation().x(), 10.0, 1e-9);  // frame 12 lies 10 m ahead of frame 2
  EXPECT_EQ(last[4].nearest, nullptr);  // far ones serve the shift fits only
  ASSERT_NE(last[4].index, nullptr);
  // Frames out of order start over: no far neighbour.
  SegmentationContext again;
  again.scan = &scans[5];
  again.previous_scan = &scans[4];
  again.next_scan = &scans[6];
  again.frame = 5;
  again.T_world_t = poseAt(5.f);
  EXPECT_EQ(source.of(again).size(), 2u);
}

}  // namespace
}  // namespace riw::lidar_motion
