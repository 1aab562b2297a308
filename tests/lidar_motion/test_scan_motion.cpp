// The LiDAR motion test on constructed scenes (the map-cleaning tests' box caster): a car that
// drives away is flagged, a parked car is not, a car hidden in the next scan is not, a wall cut
// differently by a parked car's shadow is not.
#include <riw/lidar_motion/scan_motion.hpp>

#include <gtest/gtest.h>

#include "slam/box_scene.hpp"

namespace riw::lidar_motion {
namespace {

using slam::box_scene::Box;
using slam::box_scene::castScan;
using slam::box_scene::poseAt;

const Box kCarAt8{{8.f, -1.f, 0.f}, {12.f, 1.f, 1.5f}};

/// Scan t from x = 0 and its next scan from x = x_next; T_next_t from the two sensor poses.
NeighbourScan next(const PointCloud& scan, float x_next) { return {&scan, poseAt(x_next).inverse() * poseAt(0.f)}; }

size_t pointsInside(const PointCloud& scan, const std::vector<uint8_t>& flags, const Box& world_box) {
  size_t n = 0;
  for (size_t i = 0; i < scan.size(); ++i)
    if (flags[i] && world_box.contains(scan.xyz[i] + Eigen::Vector3f(0.f, 0.f, 1.73f), 0.05f)) ++n;
  return n;
}

TEST(ScanMotion, ACarThatDrivesAwayIsFlaggedWhole) {
  const PointCloud t = castScan(0.f, {kCarAt8});
  const Box moved{{11.f, -1.f, 0.f}, {15.f, 1.f, 1.5f}};
  const PointCloud t1 = castScan(1.f, {moved});
  const ScanMotion m = detectMovingClusters(t, {next(t1, 1.f)}, ScanMotionConfig{});
  ASSERT_EQ(m.clusters.size(), 1u);
  EXPECT_GT(m.scores[0], 0.5f);
  size_t car_points = 0;
  for (const auto& p : t.xyz) car_points += kCarAt8.contains(p + Eigen::Vector3f(0.f, 0.f, 1.73f), 0.05f);
  // Every flagged point is on the car, and most of the car's non-ground points are flagged.
  size_t flagged = 0;
  for (uint8_t f : m.moving) flagged += f;
  EXPECT_EQ(pointsInside(t, m.moving, kCarAt8), flagged);
  EXPECT_GT(flagged, car_points * 3 / 4);
}

TEST(ScanMotion, AParkedCarIsNot) {
  const PointCloud t = castScan(0.f, {kCarAt8});
  const PointCloud t1 = castScan(1.f, {kCarAt8});
  const ScanMotion m = detectMovingClusters(t, {next(t1, 1.f)}, ScanMotionConfig{});
  EXPECT_TRUE(m.clusters.empty());
  // Its points are measured where they were.
  std::vector<uint32_t> all(t.size());
  for (uint32_t i = 0; i < all.size(); ++i) all[i] = i;
  const std::vector<Evidence> e = seenThrough(t, all, next(t1, 1.f), ScanMotionConfig{});
  size_t consistent = 0, through = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    if (!kCarAt8.contains(t.xyz[i] + Eigen::Vector3f(0.f, 0.f, 1.73f), 0.05f)) continue;
    consistent += e[i] == Evidence::kConsistent;
    through += e[i] == Evidence::kSeenThrough;
  }
  EXPECT_GT(consistent, 100u);
  EXPECT_LT(through, consistent / 20);
}

TEST(ScanMotion, ACarHiddenInTheNextScanIsNot) {
  // The car moved, but a truck between the sensor and its old place hides it in the next scan:
  // no ray of that scan reaches the old place, so there is no evidence either way.
  const PointCloud t = castScan(0.f, {kCarAt8});
  const Box truck{{3.f, -4.f, 0.f}, {5.f, 4.f, 4.f}};
  const Box moved{{11.f, -1.f, 0.f}, {15.f, 1.f, 1.5f}};
  const PointCloud t1 = castScan(1.f, {truck, moved});
  EXPECT_TRUE(detectMovingClusters(t, {next(t1, 1.f)}, ScanMotionConfig{}).clusters.empty());
}

TEST(ScanMotion, AWallCutDifferentlyByAParkedCarsShadowIsNot) {
  // A wall beside the road behind a parked car: the car's shadow on the wall moves as the ego
  // does, so scan t and t+1 see different pieces of it; nothing is seen through.
  const Box wall{{5.f, 6.f, 0.f}, {25.f, 6.5f, 3.f}};
  const Box parked{{9.f, 3.f, 0.f}, {13.f, 5.f, 1.5f}};
  const PointCloud t = castScan(0.f, {wall, parked});
  const PointCloud t1 = castScan(2.f, {wall, parked});
  EXPECT_TRUE(detectMovingClusters(t, {next(t1, 2.f)}, ScanMotionConfig{}).clusters.empty());
}

TEST(ScanMotion, AnApproachingCarIsFlaggedByThePreviousScan) {
  // At t the car is at 8-12 m; a frame earlier it was 3 m farther: the previous scan measured
  // farther along the rays of the car's points at t (the next scan alone is occluded by it).
  const PointCloud t = castScan(0.f, {kCarAt8});
  const Box earlier{{11.f, -1.f, 0.f}, {15.f, 1.f, 1.5f}};
  const PointCloud t_1 = castScan(-1.f, {earlier});
  const Box later{{5.f, -1.f, 0.f}, {9.f, 1.f, 1.5f}};
  const PointCloud t1 = castScan(1.f, {later});
  const NeighbourScan previous{&t_1, poseAt(-1.f).inverse() * poseAt(0.f)};
  EXPECT_TRUE(detectMovingClusters(t, {next(t1, 1.f)}, ScanMotionConfig{}).clusters.empty());
  EXPECT_EQ(detectMovingClusters(t, {previous, next(t1, 1.f)}, ScanMotionConfig{}).clusters.size(), 1u);
}

TEST(ScanMotion, ACarThatCarriesOnARecentlyMovingOneIsTracked) {
  // Two cars the next scan sees unmoved (a car that creeps looks so between two scans); a
  // recent keyframe found the first moving, 0.2 m behind where it stands now.
  const Box parked{{8.f, 4.f, 0.f}, {12.f, 6.f, 1.5f}};
  const PointCloud t = castScan(0.f, {kCarAt8, parked});
  const PointCloud t1 = castScan(1.f, {kCarAt8, parked});
  const Eigen::Vector3f sensor(0.f, 0.f, 1.73f);
  const auto carPoints = [&](const Eigen::Vector3f& shift) {
    std::vector<Eigen::Vector3f> out;
    for (const Eigen::Vector3f& p : t.xyz)
      if (kCarAt8.contains(p + sensor, 0.05f) && p.z() + sensor.z() > 0.05f) out.push_back(p + shift);
    return out;
  };
  ASSERT_GT(carPoints({0.f, 0.f, 0.f}).size(), 200u);
  EXPECT_TRUE(detectMovingClusters(t, {next(t1, 1.f)}, ScanMotionConfig{}).clusters.empty());
  const ScanMotion m = detectMovingClusters(t, {next(t1, 1.f)}, ScanMotionConfig{}, carPoints({-0.2f, 0.f, 0.f}));
  ASSERT_EQ(m.clusters.size(), 1u);
  EXPECT_EQ(m.tracked, std::vector<uint8_t>{1});
  size_t flagged = 0;
  for (uint8_t f : m.moving) flagged += f;
  EXPECT_EQ(pointsInside(t, m.moving, kCarAt8), flagged);  // the parked car stays
  EXPECT_EQ(pointsInside(t, m.moving, parked), 0u);
  // Moving points 2 m away (another car's path) carry nothing on.
  EXPECT_TRUE(detectMovingClusters(t, {next(t1, 1.f)}, ScanMotionConfig{}, carPoints({0.f, 2.f, 0.f})).clusters.empty());
}

TEST(ScanMotion, APersonWalkingAwayIsFlaggedAPostAndALowBoxAreNot) {
  // A person (0.5 x 0.5 x 1.7 m) walks 1 m away between the scans; beside the road stand a post
  // (0.2 x 0.2 x 3 m, a footprint diagonal under person_min_extent) and a low box (0.6 x 0.6 x 0.8 m, narrower than a car and lower than a person), both left
  // where they are. Even when the
  // next scan sees through all of them (the static ones swapped for a wall behind, as if they had
  // gone), the post and the low box are no candidates.
  const Box person{{10.f, -0.25f, 0.f}, {10.5f, 0.25f, 1.7f}};
  const Box walked{{11.f, -0.25f, 0.f}, {11.5f, 0.25f, 1.7f}};
  const Box post{{9.f, 4.f, 0.f}, {9.2f, 4.2f, 3.f}};
  const Box low{{9.f, -4.6f, 0.f}, {9.6f, -4.f, 0.8f}};
  const PointCloud t = castScan(0.f, {person, post, low});
  const ScanMotion walking = detectMovingClusters(t, {next(castScan(1.f, {walked, post, low}), 1.f)}, ScanMotionConfig{});
  ASSERT_EQ(walking.clusters.size(), 1u);
  EXPECT_GT(pointsInside(t, walking.moving, person), 30u);
  const ScanMotion gone = detectMovingClusters(t, {next(castScan(1.f, {walked}), 1.f)}, ScanMotionConfig{});
  EXPECT_EQ(pointsInside(t, gone.moving, post), 0u);
  EXPECT_EQ(pointsInside(t, gone.moving, low), 0u);
  ScanMotionConfig low_people;  // the height rule is what keeps the low box out
  low_people.person_min_height = 0.3;
  EXPECT_GT(pointsInside(t, detectMovingClusters(t, {next(castScan(1.f, {walked}), 1.f)}, low_people).moving, low), 20u);
  // Without the person rule a person is too narrow to be judged.
  ScanMotionConfig cars_only;
  cars_only.person_min_extent = cars_only.min_extent;
  EXPECT_TRUE(detectMovingClusters(t, {next(castScan(1.f, {walked, post, low}), 1.f)}, cars_only).clusters.empty());
}

}  // namespace
}  // namespace riw::lidar_motion
