// The static check on constructed scenes (the map-cleaning tests' box caster): a parked car the
// ego car passes stands still against t-1 and t+1, a car moving at 0.3 m per frame or more does
// not, a lone wall proves nothing (a shift along it is not observable), and masks of objects
// that stand still are dropped; the neighbours' poses are found without any prediction.
#include <riw/lidar_motion/static_check.hpp>

#include <gtest/gtest.h>

#include <deque>
#include <functional>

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

Frames frames(float ego_speed, const std::function<std::vector<Box>(int)>& boxes) {
  Frames f;
  f.t = castScan(0.f, boxes(0));
  for (int dt : {-1, 1}) {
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
  // Creeping at 5 cm per frame is within max_speed (8 cm): the check's blind spot, as a car
  // waiting at a junction is.
  const Frames creeping = frames(1.f, [](int dt) { return std::vector<Box>{carAt(8.f + 0.05f * dt, 3.f)}; });
  EXPECT_TRUE(standsStill(creeping.t, pointsOnBox(creeping.t, carAt(8.f, 3.f)), creeping.neighbours, config));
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
  const InstanceMasks out = dropStaticMasks(masks, objects, f.t, f.neighbours, {}, &counts);
  EXPECT_EQ(counts.judged, 2u);
  EXPECT_EQ(counts.dropped, 1u);
  EXPECT_EQ(out.scores, (std::map<uint16_t, float>{{2, 0.8f}}));
  EXPECT_EQ(cv::countNonZero(out.ids == 1), 0);
  EXPECT_EQ(cv::countNonZero(out.ids == 2), 100);
  // Without neighbours nothing is judged.
  const InstanceMasks unjudged = dropStaticMasks(masks, objects, f.t, {}, {}, &counts);
  EXPECT_EQ(counts.judged, 0u);
  EXPECT_EQ(unjudged.scores, masks.scores);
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
  EXPECT_EQ(&n[0].index->get(), &n[0].index->get());  // built once
  // A context with no neighbour scan gives none.
  SegmentationContext alone;
  alone.scan = &t;
  EXPECT_TRUE(source.of(alone).empty());
}

}  // namespace
}  // namespace riw::lidar_motion
