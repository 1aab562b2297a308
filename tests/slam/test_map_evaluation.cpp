// SA / DA / AA of the DynamicMap_Benchmark on constructed maps with known answers.
#include <riw/core/error.hpp>
#include <riw/slam/map/map_evaluation.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace riw::slam {
namespace {

// 100 static + 50 dynamic ground-truth points on a 1 m grid.
PointCloud groundTruth() {
  PointCloud gt;
  for (int i = 0; i < 150; ++i) {
    gt.push({static_cast<float>(i % 10), static_cast<float>(i / 10), 0.5f}, 0.f);
    gt.dynamic.push_back(i >= 100 ? 1 : 0);
  }
  return gt;
}

TEST(MapScore, KnownKeptAndRemovedCountsGiveKnownScores) {
  const PointCloud gt = groundTruth();
  PointCloud map;
  const Eigen::Vector3f near(0.03f, -0.02f, 0.02f);  // 0.041 m: within 0.05 m
  for (int i = 0; i < 90; ++i) map.push(gt.xyz[i] + near, 0.f);          // 90 static kept
  for (int i = 100; i < 105; ++i) map.push(gt.xyz[i] + near, 0.f);       // 5 dynamic kept
  for (int i = 90; i < 100; ++i) map.push(gt.xyz[i] + Eigen::Vector3f(0.06f, 0, 0), 0.f);  // too far
  map.push({100.f, 100.f, 100.f}, 0.f);                                  // unrelated point
  const MapScores s = scoreMap(map, gt);
  EXPECT_EQ(s.gt_static, 100u);
  EXPECT_EQ(s.gt_dynamic, 50u);
  EXPECT_EQ(s.static_kept, 90u);
  EXPECT_EQ(s.dynamic_removed, 45u);
  EXPECT_DOUBLE_EQ(s.sa, 0.9);
  EXPECT_DOUBLE_EQ(s.da, 0.9);
  EXPECT_DOUBLE_EQ(s.aa, 0.9);
  EXPECT_DOUBLE_EQ(s.ha, 0.9);
  EXPECT_EQ(s.map_points, map.size());

  // A wider tolerance counts the 0.06 m points as kept: SA 1.0, AA sqrt(0.9).
  MapEvalConfig wide;
  wide.tolerance = 0.07;
  const MapScores w = scoreMap(map, gt, wide);
  EXPECT_DOUBLE_EQ(w.sa, 1.0);
  EXPECT_NEAR(w.aa, std::sqrt(0.9), 1e-12);
}

TEST(MapScore, EmptyMapRemovesEverythingAndFlagsAreRequired) {
  const MapScores s = scoreMap(PointCloud{}, groundTruth());
  EXPECT_DOUBLE_EQ(s.sa, 0.0);
  EXPECT_DOUBLE_EQ(s.da, 1.0);
  EXPECT_DOUBLE_EQ(s.aa, 0.0);
  PointCloud unflagged;
  unflagged.push({0, 0, 0}, 0);
  EXPECT_THROW(scoreMap(PointCloud{}, unflagged), Error);
}

PointCloud labelledScan() {
  PointCloud scan;
  // Static points along x at 0.5 m spacing (class 40, road), 4 moving-car points at x = 3.02..3.08,
  // and one point beyond the 50 m range.
  for (int i = 1; i <= 10; ++i) {
    scan.push({0.5f * static_cast<float>(i) + 0.01f, 0.01f, 0.01f}, 0.f);
    scan.label.push_back(makeLabel(40, 0));
  }
  for (int i = 0; i < 4; ++i) {
    scan.push({3.02f + 0.02f * static_cast<float>(i), 1.01f, 0.01f}, 0.f);
    scan.label.push_back(makeLabel(252, 3));
  }
  scan.push({60.f, 0.f, 0.f}, 0.f);
  scan.label.push_back(makeLabel(40, 0));
  return scan;
}

TEST(GroundTruthSet, RawPointsAreTransformedToTheWorldAndRangeLimited) {
  GroundTruthMap gt;
  const SE3 pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(100, 0, 0));
  gt.addScan(labelledScan(), pose);
  const PointCloud p = gt.points();
  ASSERT_EQ(p.size(), 14u);  // the 60 m point is dropped
  EXPECT_NEAR(p.xyz[0].x(), 100.51f, 1e-4);
  size_t dynamic = 0;
  for (uint8_t d : p.dynamic) dynamic += d;
  EXPECT_EQ(dynamic, 4u);
  PointCloud unlabelled;
  unlabelled.push({1, 1, 1}, 0);
  EXPECT_THROW(gt.addScan(unlabelled, pose), Error);
}

TEST(GroundTruthSet, VoxelModeComparesVoxelsAndCountsPoints) {
  MapEvalConfig config;
  config.voxel = 0.1;
  GroundTruthMap gt(config);
  PointCloud scan = labelledScan();
  // A static point in the car's voxel [3.0, 3.1) x [1.0, 1.1) x [0, 0.1): 4 moving + 1 static.
  scan.push({3.05f, 1.05f, 0.05f}, 0.f);
  scan.label.push_back(makeLabel(50, 0));
  gt.addScan(scan, SE3());
  const PointCloud points = gt.points();
  const std::vector<uint32_t> weights = gt.weights();
  ASSERT_EQ(points.size(), 12u);  // 10 static voxels + the car voxel's static and moving entries
  ASSERT_EQ(weights.size(), points.size());
  size_t moving_entries = 0, total = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    total += weights[i];
    if (!points.dynamic[i]) continue;
    ++moving_entries;
    EXPECT_EQ(weights[i], 4u);
    EXPECT_TRUE(points.xyz[i].isApprox(Eigen::Vector3f(3.05f, 1.05f, 0.05f)));
  }
  EXPECT_EQ(moving_entries, 1u);
  EXPECT_EQ(total, 15u);
  // A map with centroids anywhere inside 9 of the 10 road voxels and none in the car voxel:
  // 9 of 11 static points kept, all 4 moving points removed.
  PointCloud map;
  for (int i = 1; i <= 9; ++i) map.push({0.5f * static_cast<float>(i) + 0.07f, 0.08f, 0.02f}, 0.f);
  const MapScores s = scoreMap(map, gt, config);
  EXPECT_EQ(s.gt_static, 11u);
  EXPECT_EQ(s.gt_dynamic, 4u);
  EXPECT_EQ(s.static_kept, 9u);
  EXPECT_EQ(s.dynamic_removed, 4u);
  EXPECT_DOUBLE_EQ(s.sa, 9.0 / 11.0);
  EXPECT_DOUBLE_EQ(s.da, 1.0);
  // Keeping the car voxel keeps its static point and all its moving points.
  map.push({3.01f, 1.09f, 0.01f}, 0.f);
  const MapScores with_car = scoreMap(map, gt, config);
  EXPECT_EQ(with_car.static_kept, 10u);
  EXPECT_EQ(with_car.dynamic_removed, 0u);
  EXPECT_THROW(scoreMap(map, points, config, {1, 2}), Error);
}

}  // namespace
}  // namespace riw::slam
