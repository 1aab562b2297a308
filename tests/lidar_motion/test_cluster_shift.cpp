// The cluster-shift test on constructed scenes (the map-cleaning tests' box caster) and its
// two pure parts on hand-made numbers: a creeping car too slow for the see-through test is
// found, a parked car passed by the ego car is not, a known shift is recovered, and the velocity
// agreement follows its closed form.
#include <riw/lidar_motion/cluster_shift.hpp>
#include <riw/lidar_motion/scan_motion.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>

#include "slam/box_scene.hpp"

namespace riw::lidar_motion {
namespace {

using slam::box_scene::Box;
using slam::box_scene::castScan;
using slam::box_scene::pointsOnBox;
using slam::box_scene::poseAt;

Box carAt(float x, float y = -1.f) { return {{x, y, 0.f}, {x + 4.f, y + 2.f, 1.5f}}; }

TEST(ColumnIndex, FindsExactlyThePointsInsideABox) {
  const PointCloud scan = castScan(0.f, {carAt(8.f)});
  const ColumnIndex index(scan, 1.0);
  const Eigen::Vector3f lo(6.3f, -2.5f, -1.6f), hi(12.7f, 1.2f, 0.5f);
  std::vector<uint32_t> expected;
  for (uint32_t i = 0; i < scan.size(); ++i)
    if ((scan.xyz[i].array() >= lo.array()).all() && (scan.xyz[i].array() <= hi.array()).all()) expected.push_back(i);
  std::vector<uint32_t> found = index.inside(lo, hi);
  std::sort(found.begin(), found.end());
  ASSERT_GT(expected.size(), 100u);
  EXPECT_EQ(found, expected);
  EXPECT_TRUE(index.inside({100.f, 100.f, 0.f}, {101.f, 101.f, 1.f}).empty());
}

TEST(ClusterShift, RecoversAKnownShiftOfACar) {
  // Same sensor pose, a car in the next lane (its rear and one side in view) 0.3 m farther and
  // 0.1 m to the left: the fit in scan t's frame.
  const PointCloud t = castScan(0.f, {carAt(8.f, 2.f)});
  const PointCloud other = castScan(0.f, {carAt(8.3f, 2.1f)});
  const std::vector<uint32_t> car = pointsOnBox(t, carAt(8.f, 2.f));
  ASSERT_GT(car.size(), 200u);
  const ShiftFit fit = fitClusterShift(t, car, other, ColumnIndex(other), SE3(), Eigen::Vector2f::Zero(), ClusterShiftConfig{});
  ASSERT_TRUE(fit.converged);
  EXPECT_NEAR(fit.shift.x(), 0.3f, 0.03f);
  EXPECT_NEAR(fit.shift.y(), 0.1f, 0.03f);
  EXPECT_GT(fit.inlier_share, 0.8);
  // A parked car: no shift.
  const ShiftFit parked = fitClusterShift(t, car, t, ColumnIndex(t), SE3(), Eigen::Vector2f::Zero(), ClusterShiftConfig{});
  ASSERT_TRUE(parked.converged);
  EXPECT_LT(parked.shift.norm(), 0.01f);
}

TEST(ClusterShift, AgreedVelocityIsTheLeastSquaresFitThroughTheOrigin) {
  ClusterShiftConfig c;
  c.min_displacement = 0.3;
  using Shifts = std::vector<std::pair<double, Eigen::Vector2f>>;
  // d = v dt with v = (0.1, 0): sum dt d / sum dt^2 = (0.1 + 0.4 + 0.4 + 1.6) / (1 + 4 + 4 + 16).
  const Shifts steady = {{1, {0.1f, 0.f}}, {2, {0.2f, 0.f}}, {-2, {-0.2f, 0.f}}, {4, {0.4f, 0.f}}};
  const auto v = agreedVelocity(steady, c);
  ASSERT_TRUE(v.has_value());
  EXPECT_NEAR(v->x(), 0.1f, 1e-6f);
  EXPECT_NEAR(v->y(), 0.f, 1e-6f);
  // Up to dt 2 the car has moved 0.2 m: below min_displacement.
  EXPECT_FALSE(agreedVelocity(Shifts(steady.begin(), steady.begin() + 3), c).has_value());
  // A fit against the others: v = (0.1 + 0.4 - 0.4 + 1.6) / 25 = 0.068; |d - v dt| at dt -2 is
  // 0.336 > max(0.1, 0.3 x 0.136).
  Shifts against = steady;
  against[2].second = {0.2f, 0.f};
  EXPECT_FALSE(agreedVelocity(against, c).has_value());
  // Two fits never agree (min_agreeing_fits 3), however far the car moved.
  EXPECT_FALSE(agreedVelocity({{4, {1.f, 0.f}}, {8, {2.f, 0.f}}}, c).has_value());
  EXPECT_TRUE(agreedVelocity({{2, {0.5f, 0.f}}, {4, {1.f, 0.f}}, {8, {2.f, 0.f}}}, c).has_value());
  // Faster than max_speed.
  EXPECT_FALSE(agreedVelocity({{1, {3.5f, 0.f}}, {2, {7.f, 0.f}}, {3, {10.5f, 0.f}}}, c).has_value());
}

TEST(ClusterShift, ObservabilityIsTheMeanSquaredNormalComponentAlongTheShift) {
  // A wall in the plane y = 5 (normals along y): a shift along it is not observable, across it is.
  PointCloud wall;
  for (float x = 0.f; x <= 4.f; x += 0.1f)
    for (float z = 0.f; z <= 1.5f; z += 0.1f) wall.push(Eigen::Vector3f(x, 5.f, z), 1.f);
  std::vector<uint32_t> all(wall.size());
  for (uint32_t i = 0; i < all.size(); ++i) all[i] = i;
  EXPECT_LT(shiftObservability(wall, all, Eigen::Vector2f(1.f, 0.f)), 0.01);
  EXPECT_GT(shiftObservability(wall, all, Eigen::Vector2f(0.f, 1.f)), 0.99);
  // At 45 deg to the wall: cos^2 45 = 0.5.
  EXPECT_NEAR(shiftObservability(wall, all, Eigen::Vector2f(1.f, 1.f).normalized()), 0.5, 0.01);
}

/// Scan t at frame 0 and neighbours at frames dt (ego at ego_speed dt, car at car_x(dt)).
struct Sequence {
  PointCloud t;
  std::vector<PointCloud> scans;
  std::vector<NeighbourScan> neighbours;
};

Sequence sequence(float ego_speed, const std::function<Box(int)>& car, const std::vector<int>& dts) {
  Sequence s;
  s.t = castScan(0.f, {car(0)});
  s.scans.reserve(dts.size());
  for (int dt : dts) {
    const float x = ego_speed * static_cast<float>(dt);
    s.scans.push_back(castScan(x, {car(dt)}));
    s.neighbours.push_back({&s.scans.back(), poseAt(x).inverse() * poseAt(0.f), static_cast<double>(dt)});
  }
  return s;
}

TEST(ClusterShift, ACreepingCarTooSlowForTheSeeThroughTestIsFlaggedByItsShift) {
  // 5 cm per frame (0.5 m/s at 10 Hz) away from a waiting ego car: 8 frames later its rear is
  // 0.4 m farther, inside the see-through margin (0.5 m).
  const auto creeping = [](int dt) { return carAt(8.f + 0.05f * static_cast<float>(dt)); };
  const Sequence s = sequence(0.f, creeping, {-8, -5, -3, -1, 1, 3, 5, 8});
  ScanMotionConfig c;
  EXPECT_TRUE(detectMovingClusters(s.t, s.neighbours, c).clusters.empty());
  c.shift_test = true;
  const ScanMotion m = detectMovingClusters(s.t, s.neighbours, c);
  ASSERT_EQ(m.clusters.size(), 1u);
  EXPECT_EQ(m.shifted_clusters, 1u);
  const std::vector<uint32_t> car = pointsOnBox(s.t, carAt(8.f));
  size_t on_car = 0;
  for (uint32_t i : car) on_car += m.moving[i];
  EXPECT_GT(on_car, car.size() * 3 / 4);
}

TEST(ClusterShift, AParkedCarPassedByTheEgoCarIsNot) {
  // The ego car drives by at 1 m per frame: the car beside the road is seen from the back, the
  // side and the front; the visible part moves, the car does not.
  const auto parked = [](int) { return carAt(8.f, 3.f); };
  const Sequence s = sequence(1.f, parked, {-8, -5, -3, -1, 1, 3, 5, 8});
  ScanMotionConfig c;
  c.shift_test = true;
  const ScanMotion m = detectMovingClusters(s.t, s.neighbours, c);
  EXPECT_TRUE(m.clusters.empty());
  // And the same car driving beside the ego car at 0.6 m per frame more is found.
  const auto overtaking = [](int dt) { return carAt(8.f + 1.6f * static_cast<float>(dt), 3.f); };
  const Sequence o = sequence(1.f, overtaking, {-3, -1, 1, 3});
  EXPECT_FALSE(detectMovingClusters(o.t, o.neighbours, c).clusters.empty());
}

}  // namespace
}  // namespace riw::lidar_motion
