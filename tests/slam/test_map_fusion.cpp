// MapFusion: OctoMap ray casting carves out a box that moved away, keeps the wall behind it and
// the road under the sensor; the cleaned map holds no box points.
#include <riw/core/error.hpp>
#include <riw/slam/map/map_fusion.hpp>
#include <riw/slam/map/voxel_grid.hpp>

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <set>

#include "test_support.hpp"

namespace riw::slam {
namespace {

// Points on the plane x = 20 (y in [-4, 4], z in [-1, 3]) and, optionally, on the front face of
// a box at x = 10 (y in [-1, 1], z in [0.2, 1.4]); wall points hidden behind the box from the
// origin are left out.
PointCloud wallScan(const Eigen::Vector3f& origin, bool with_box) {
  PointCloud scan;
  const float box_x = 10.f;
  for (float y = -4.f; y <= 4.f; y += 0.05f)
    for (float z = -1.f; z <= 3.f; z += 0.05f) {
      const Eigen::Vector3f wall(20.f, y, z);
      if (with_box) {
        const float s = (box_x - origin.x()) / (wall.x() - origin.x());
        const Eigen::Vector3f at_box = origin + s * (wall - origin);
        if (std::abs(at_box.y()) <= 1.f && at_box.z() >= 0.2f && at_box.z() <= 1.4f) continue;  // occluded
      }
      scan.push(wall, 1.f);
    }
  if (with_box)
    for (float y = -1.f; y <= 1.f; y += 0.05f)
      for (float z = 0.2f; z <= 1.4f; z += 0.05f) scan.push({box_x, y, z}, 2.f);
  return scan;
}

MapFusionConfig testConfig() {
  MapFusionConfig c;
  c.min_range = 0.5;
  return c;
}

class MapFusionCarving : public ::testing::TestWithParam<double> {};

TEST_P(MapFusionCarving, ABoxThatMovedAwayEndsFreeAndLeavesTheCleanedMap) {
  MapFusionConfig config = testConfig();
  config.ray_voxel = GetParam();
  MapFusion fusion(config);
  const Eigen::Vector3f first(0.f, 0.f, 0.8f);
  FusionInsertStats s = fusion.insertWorld(wallScan(first, true), first.cast<double>());
  EXPECT_GT(s.rays, 0u);
  // About 620 non-ground leaves are hit; 0.4 m ray cells hold about 4 of them on a plane.
  if (config.ray_voxel > 0) {
    EXPECT_LT(s.rays, 250u);
  } else {
    EXPECT_GT(s.rays, 550u);
  }
  EXPECT_TRUE(fusion.isOccupied({10.0, 0.0, 0.8}));  // the box, seen once
  // The default sensor model (hit 0.7, miss 0.45) needs five misses to undo one hit.
  const Eigen::Vector3f later[] = {{1.f, 0.f, 0.8f}, {2.f, 0.3f, 0.8f}, {3.f, -0.3f, 0.9f},
                                   {4.f, 0.f, 0.7f}, {5.f, 0.2f, 0.8f}, {6.f, -0.2f, 0.8f}};
  for (const Eigen::Vector3f& o : later) fusion.insertWorld(wallScan(o, false), o.cast<double>());
  EXPECT_EQ(fusion.numScans(), 7u);

  // Every leaf the box occupied is free now; the wall is occupied.
  for (double y = -0.9; y <= 0.9; y += 0.2)
    for (double z = 0.3; z <= 1.3; z += 0.2) {
      const auto p = fusion.occupancy({10.05, y, z});
      ASSERT_TRUE(p.has_value()) << y << " " << z;
      EXPECT_LT(*p, 0.5) << "box leaf at y=" << y << " z=" << z;
    }
  for (double y = -3.9; y <= 3.9; y += 0.5)
    for (double z = -0.9; z <= 2.9; z += 0.5) EXPECT_TRUE(fusion.isOccupied({20.05, y, z})) << y << " " << z;

  const PointCloud accumulated = fusion.accumulatedMap();
  const PointCloud cleaned = fusion.cleanedMap();
  size_t box_before = 0, wall_before = 0, wall_after = 0;
  for (const auto& p : accumulated.xyz) (p.x() < 15.f ? box_before : wall_before)++;
  for (const auto& p : cleaned.xyz) {
    EXPECT_GT(p.x(), 15.f) << "box point left in the cleaned map";
    ++wall_after;
  }
  EXPECT_GT(box_before, 100u);
  EXPECT_GE(wall_after, wall_before * 99 / 100);
}

TEST(MapFusionFullResolution, KeepsEveryFusedPointOfTheKeptVoxelsAndNoneOfTheBox) {
  MapFusionConfig config = testConfig();
  MapFusion fusion(config);
  const Eigen::Vector3f first(0.f, 0.f, 0.8f);
  const PointCloud with_box = wallScan(first, true);
  fusion.insertWorld(with_box, first.cast<double>());
  size_t wall_points = 0;
  for (const auto& p : with_box.xyz) wall_points += p.x() > 15.f;
  const size_t box_points = with_box.size() - wall_points;
  const Eigen::Vector3f later[] = {{1.f, 0.f, 0.8f}, {2.f, 0.3f, 0.8f}, {3.f, -0.3f, 0.9f},
                                   {4.f, 0.f, 0.7f}, {5.f, 0.2f, 0.8f}, {6.f, -0.2f, 0.8f}};
  for (const Eigen::Vector3f& o : later) {
    const PointCloud scan = wallScan(o, false);
    wall_points += scan.size();
    fusion.insertWorld(scan, o.cast<double>());
  }
  // Every point went in as given (the 0.05 m grid of the scans is finer than the 0.1 m voxels).
  EXPECT_EQ(fusion.numFullResolutionPoints(), wall_points + box_points);
  const MapCleaning cleaning = fusion.clean();
  EXPECT_GT(cleaning.cleaned_full.size(), 5 * cleaning.cleaned.size());  // several scans per voxel
  // A full-resolution point is kept exactly when its voxel's centroid is.
  const float inv = static_cast<float>(1.0 / config.map_voxel);
  std::set<uint64_t> kept;
  for (const auto& p : cleaning.cleaned.xyz) kept.insert(packVoxelKey(voxelKeyOf(p, inv)));
  size_t kept_wall = 0;
  for (const auto& p : cleaning.cleaned_full.xyz) {
    EXPECT_GT(p.x(), 15.f) << "box point left in the full-resolution map";
    EXPECT_TRUE(kept.count(packVoxelKey(voxelKeyOf(p, inv))));
    ++kept_wall;
  }
  EXPECT_GE(kept_wall, wall_points * 99 / 100);
  // Without full_resolution nothing is kept.
  config.full_resolution = false;
  MapFusion lean(config);
  lean.insertWorld(with_box, first.cast<double>());
  EXPECT_EQ(lean.numFullResolutionPoints(), 0u);
  EXPECT_TRUE(lean.clean().cleaned_full.empty());
}

// One ray per occupied leaf, and one per 0.4 m cell (fewer rays, every leaf still a hit).
INSTANTIATE_TEST_SUITE_P(RayVoxel, MapFusionCarving, ::testing::Values(0.0, 0.4));

TEST(MapFusionCarvingOnce, WithoutLaterObservationsTheBoxStays) {
  MapFusion fusion(testConfig());
  const Eigen::Vector3f o(0.f, 0.f, 0.8f);
  fusion.insertWorld(wallScan(o, true), o.cast<double>());
  size_t box = 0;
  for (const auto& p : fusion.cleanedMap().xyz) box += p.x() < 15.f;
  EXPECT_GT(box, 100u);
}

// A flat road 1.73 m below a sensor driving along x, seen by rings of rays.
PointCloud roadScan() {
  PointCloud scan;
  for (int ring = 0; ring < 40; ++ring) {
    const double elevation = -0.05 - 0.012 * ring;  // rad below horizontal
    const double range = 1.73 / std::tan(-elevation);
    if (range > 25) continue;
    for (int a = 0; a < 360; ++a) {
      const double az = a * M_PI / 180;
      scan.push({static_cast<float>(range * std::cos(az)), static_cast<float>(range * std::sin(az)), -1.73f}, 0.f);
    }
  }
  return scan;
}

size_t occupiedRoadPoints(const MapFusion& fusion) {
  size_t n = 0;
  for (const auto& p : fusion.accumulatedMap().xyz) n += fusion.isOccupied(p.cast<double>());
  return n;
}

TEST(MapFusionGround, GroundInsertedWithoutRaysIsNotErodedByGrazingRays) {
  // Plain OctoMap (every ray cast, no free margin, miss 0.4) against the defaults.
  MapFusionConfig with = testConfig(), without = testConfig();
  without.ground_without_rays = false;
  without.free_margin = 0;
  without.prob_miss = 0.4;
  MapFusion keep(with), erode(without);
  const PointCloud road = roadScan();
  for (int k = 0; k < 4; ++k) {
    const SE3 pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1.5 * k, 0.0, 0.0));
    keep.insert(road, pose);
    erode.insert(road, pose);
  }
  const size_t total = keep.accumulatedMap().size();
  EXPECT_EQ(occupiedRoadPoints(keep), total);
  EXPECT_LT(occupiedRoadPoints(erode), total * 95 / 100) << "grazing rays should erode a ray-cast road";
}

TEST(MapFusionIo, OctreeRoundTripAndBadInput) {
  MapFusion fusion(testConfig());
  const Eigen::Vector3f o(0.f, 0.f, 0.8f);
  PointCloud scan = wallScan(o, false);
  scan.push(Eigen::Vector3f(std::nanf(""), 1.f, 1.f), 0.f);
  const FusionInsertStats s = fusion.insertWorld(scan, o.cast<double>());
  EXPECT_EQ(s.used, scan.size() - 1);
  EXPECT_THROW(fusion.insertWorld(scan, o.cast<double>(), std::vector<uint8_t>(3, 0)), Error);
  MapFusionConfig bad;
  bad.resolution = 0.0;
  EXPECT_THROW(MapFusion{bad}, Error);

  test::TempDir dir;
  const std::string path = dir.file("map.bt");
  fusion.writeOctree(path);
  octomap::OcTree loaded(0.1);
  ASSERT_TRUE(loaded.readBinary(path));
  EXPECT_DOUBLE_EQ(loaded.getResolution(), 0.2);
  EXPECT_EQ(loaded.getNumLeafNodes(), fusion.octree().getNumLeafNodes());
  const octomap::OcTreeNode* wall = loaded.search(20.05, 0.0, 1.0);
  ASSERT_NE(wall, nullptr);
  EXPECT_TRUE(loaded.isNodeOccupied(wall));
  const octomap::OcTreeNode* free_leaf = loaded.search(10.0, 0.0, 1.0);
  ASSERT_NE(free_leaf, nullptr);
  EXPECT_FALSE(loaded.isNodeOccupied(free_leaf));
}

}  // namespace
}  // namespace riw::slam
