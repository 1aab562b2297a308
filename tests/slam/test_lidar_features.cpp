// LiDAR preprocessing and LOAM feature extraction: rings, sweep time, voxel filter, dynamic
// flags, smoothness (Eq. 1), and features on a synthetic corner and plane.
#include <riw/slam/lidar/features.hpp>
#include <riw/slam/lidar/preprocess.hpp>
#include <riw/slam/lidar/voxel_filter.hpp>

#include <gtest/gtest.h>

#include <limits>

#include <cmath>

#include "lidar_scene.hpp"

namespace riw::slam::lidar {
namespace {

/// One ring sweeping a room corner: the wall x = 5 (y < 0) and the wall y = 5 ... seen from the
/// origin at a fixed elevation, points in azimuth order (angles in [a0, a1]).
RingScan ringOverCorner(double a0_deg, double a1_deg, int n) {
  RingScan scan;
  scan.ring_begin = {0};
  for (int i = 0; i < n; ++i) {
    const double az = (a0_deg + (a1_deg - a0_deg) * i / (n - 1)) * M_PI / 180.0;
    const Eigen::Vector2d d(std::cos(az), std::sin(az));
    // Walls x = 5 and y = 5: the nearer one along the ray.
    const double tx = d.x() > 1e-9 ? 5.0 / d.x() : 1e9, ty = d.y() > 1e-9 ? 5.0 / d.y() : 1e9;
    const double t = std::min(tx, ty);
    scan.points.emplace_back(static_cast<float>(t * d.x()), static_cast<float>(t * d.y()), -1.0f);
    scan.time.push_back(static_cast<float>(i) / n);
  }
  scan.ring_begin.push_back(static_cast<uint32_t>(scan.points.size()));
  return scan;
}

TEST(LidarFeatures, SmoothnessIsZeroOnALineAndHandComputedAtACorner) {
  std::vector<Eigen::Vector3f> line, corner;
  for (int i = -5; i <= 5; ++i) line.emplace_back(0.1f * i, 2.0f, 0.0f);
  EXPECT_NEAR(smoothness(line.data(), 5, 5), 0.0, 1e-10);
  // Corner at (0, 0): arms along +x and +y with 0.1 m spacing. Sum of (X_j - X_i) over j =
  // 0.1 * (1+2+3+4+5) * ((1, 0) + (0, 1)) = (1.5, 1.5) -> |.|^2 = 4.5.
  for (int i = 5; i >= 1; --i) corner.emplace_back(0.0f, 0.1f * i, 0.0f);
  corner.emplace_back(0.0f, 0.0f, 0.0f);
  for (int i = 1; i <= 5; ++i) corner.emplace_back(0.1f * i, 0.0f, 0.0f);
  EXPECT_NEAR(smoothness(corner.data(), 5, 5), 4.5, 1e-5);
}

TEST(LidarFeatures, CornerGivesASharpPointAtTheCornerAndFlatPointsOnTheWalls) {
  // Azimuth 10..80 deg: the corner (5, 5) is at 45 deg.
  const RingScan scan = ringOverCorner(10, 80, 141);
  FeatureConfig config;
  config.less_flat_voxel = 0.0;
  const LoamFeatures f = extractFeatures(scan, config);
  ASSERT_FALSE(f.sharp.empty());
  // The sharpest point is at the corner.
  const Eigen::Vector3f corner(5.0f, 5.0f, -1.0f);
  float best = 1e9f;
  for (const auto& p : f.sharp.points) best = std::min(best, (p - corner).norm());
  EXPECT_LT(best, 0.15f);  // within two point spacings (0.06 m at 7 m range)
  // Every edge point is near the corner: the walls themselves are smooth.
  for (const auto& p : f.less_sharp.points) EXPECT_LT((p - corner).head<2>().norm(), 0.6f) << p.transpose();
  // Flat points: on a wall, away from the corner, at most max_flat per sector.
  ASSERT_FALSE(f.flat.empty());
  EXPECT_LE(f.flat.size(), static_cast<size_t>(config.max_flat * config.sectors));
  for (const auto& p : f.flat.points) {
    EXPECT_TRUE(std::abs(p.x() - 5.0f) < 1e-3f || std::abs(p.y() - 5.0f) < 1e-3f) << p.transpose();
    EXPECT_GT((p - corner).head<2>().norm(), 0.25f);
  }
  EXPECT_GE(f.less_flat.size(), f.flat.size());
}

TEST(LidarFeatures, APlaneHasNoEdges) {
  // A ring on the ground plane z = -1.7 (a circle of radius 8): smooth everywhere.
  RingScan scan;
  scan.ring_begin = {0};
  for (int i = 0; i < 1800; ++i) {
    const double az = 2 * M_PI * i / 1800.0;
    scan.points.emplace_back(8.0f * std::cos(az), 8.0f * std::sin(az), -1.7f);
    scan.time.push_back(i / 1800.0f);
  }
  scan.ring_begin.push_back(1800);
  const LoamFeatures f = extractFeatures(scan, FeatureConfig{});
  EXPECT_TRUE(f.sharp.empty());
  EXPECT_TRUE(f.less_sharp.empty());
  EXPECT_EQ(f.flat.size(), static_cast<size_t>(FeatureConfig{}.max_flat * FeatureConfig{}.sectors));
}

TEST(LidarFeatures, OccludedPointsBehindADepthJumpAreNotEdges) {
  // A near wall at y = 3 for azimuth < 60 deg, then a far wall at y = 12: the points where the
  // far wall starts (behind the near wall's end) may be occluded and must not become edges.
  RingScan scan;
  scan.ring_begin = {0};
  for (int i = 0; i < 600; ++i) {
    const double az = (30.0 + 60.0 * i / 599.0) * M_PI / 180.0;
    const double y = az < 60.0 * M_PI / 180.0 ? 3.0 : 12.0;
    const double t = y / std::sin(az);
    scan.points.emplace_back(static_cast<float>(t * std::cos(az)), static_cast<float>(y), 0.0f);
    scan.time.push_back(i / 600.0f);
  }
  scan.ring_begin.push_back(600);
  const LoamFeatures f = extractFeatures(scan, FeatureConfig{});
  for (const auto& p : f.less_sharp.points) EXPECT_LT(p.y(), 6.0f) << "edge on the occluded far side: " << p.transpose();
}

TEST(LidarPreprocess, RingsFromPointOrderMatchTheSensorRings) {
  test_scene::SensorModel model;
  model.rings = 16;
  model.steps = 900;
  const PointCloud cloud = test_scene::scan(test_scene::Street::standard(), SE3(), model);
  int count = 0;
  bool from_order = false;
  const std::vector<int> rings = computeRings(cloud.xyz, RingConfig{"auto", 16, 2.0, -24.8}, &count, &from_order);
  EXPECT_EQ(count, 16);
  EXPECT_TRUE(from_order);
  // Ring index is non-decreasing and each ring is one contiguous run of ~900 points.
  for (size_t i = 1; i < rings.size(); ++i) ASSERT_GE(rings[i], rings[i - 1]);
  // The elevation binning agrees with the order (the beams are uniform here).
  RingConfig by_elevation{"elevation", 16, 2.0 + 0.9, -24.8 - 0.9};
  const std::vector<int> rings_el = computeRings(cloud.xyz, by_elevation, &count, &from_order);
  EXPECT_FALSE(from_order);
  int agree = 0;
  for (size_t i = 0; i < rings.size(); ++i) agree += rings[i] == rings_el[i];
  EXPECT_GT(agree, static_cast<int>(0.99 * rings.size()));
  const RingScan scan = buildRingScan(cloud.xyz, RingConfig{"order", 16, 2.0, -24.8}, SweepTimeConfig{});
  EXPECT_EQ(scan.numRings(), 16u);
  EXPECT_EQ(scan.points.size(), cloud.size());
}

TEST(LidarPreprocess, SweepTimeFollowsTheAzimuth) {
  SweepTimeConfig c;  // direction -1 from 180 deg: 0 at the back, 0.5 straight ahead
  EXPECT_NEAR(sweepTime({-10, 1e-4f, 0}, c), 0.0, 1e-3);
  EXPECT_NEAR(sweepTime({10, 0, 0}, c), 0.5, 1e-6);
  EXPECT_NEAR(sweepTime({0, -10, 0}, c), 0.75, 1e-6);
  EXPECT_NEAR(sweepTime({0, 10, 0}, c), 0.25, 1e-6);
  c = SweepTimeConfig{1, 0.0, 0.5};
  EXPECT_NEAR(sweepTime({0, 10, 0}, c), 0.25, 1e-6);
  EXPECT_NEAR(sweepTime({0, -10, 0}, c), 0.75, 1e-6);
}

TEST(LidarPreprocess, FilterDropsInvalidOutOfRangeAndDynamicPoints) {
  PointCloud cloud;
  cloud.push({5, 0, 0}, 0.1f);                                      // kept
  cloud.push({1, 0, 0}, 0.1f);                                      // too close
  cloud.push({200, 0, 0}, 0.1f);                                    // too far
  cloud.push({std::numeric_limits<float>::quiet_NaN(), 0, 0}, 0);  // NaN
  cloud.push({0, 7, 0}, 0.1f);                                      // moving car
  cloud.push({0, -8, 0}, 0.1f);                                     // parked car: kept
  cloud.label = {makeLabel(40, 0), makeLabel(40, 0), makeLabel(40, 0), makeLabel(40, 0), makeLabel(252, 3),
                 makeLabel(10, 4)};
  EXPECT_EQ(markMovingFromLabels(cloud), 1u);
  const auto kept = filterPoints(cloud, PreprocessConfig{});
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_EQ(kept[0], Eigen::Vector3f(5, 0, 0));
  EXPECT_EQ(kept[1], Eigen::Vector3f(0, -8, 0));
  PreprocessConfig keep_dynamic;
  keep_dynamic.drop_dynamic = false;
  EXPECT_EQ(filterPoints(cloud, keep_dynamic).size(), 3u);
}

TEST(LidarPreprocess, VoxelFilterKeepsOnePointPerVoxel) {
  std::vector<Eigen::Vector3f> pts = {{0.1f, 0.1f, 0.1f}, {0.2f, 0.3f, 0.4f}, {1.1f, 0.1f, 0.1f}, {-0.1f, 0.1f, 0.1f},
                                      {0.9f, 0.9f, 0.9f}};
  const auto kept = voxelDownsampleIndices(pts, 1.0);
  EXPECT_EQ(kept, (std::vector<uint32_t>{0, 2, 3}));
  EXPECT_EQ(voxelDownsample(pts, 0.0).size(), pts.size());
}

TEST(LidarPreprocess, VoxelFilterWithARangeBandKeepsTheFirstInBandPointOfEachVoxel) {
  // Point 0 is too near (0.17 m): point 1 is then its voxel's first in the band; the NaN point
  // and the one at 12 m are out.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<Eigen::Vector3f> pts = {{0.1f, 0.1f, 0.1f}, {0.2f, 0.3f, 0.4f}, {nan, 0.f, 0.f}, {12.f, 0.f, 0.f},
                                      {1.1f, 0.1f, 0.1f}, {1.2f, 0.2f, 0.2f}};
  EXPECT_EQ(voxelDownsampleIndices(pts, 1.0, 0.3, 10.0), (std::vector<uint32_t>{1, 4}));
  EXPECT_EQ(voxelDownsampleIndices(pts, 0.0, 0.3, 10.0), (std::vector<uint32_t>{1, 4, 5}));
  EXPECT_EQ(voxelDownsample(pts, 1.0, 0.3, 10.0).size(), 2u);
}

}  // namespace
}  // namespace riw::slam::lidar
