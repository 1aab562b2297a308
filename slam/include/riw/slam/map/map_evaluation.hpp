#pragma once
// Point-wise map cleaning scores of the DynamicMap_Benchmark (Zhang et al., "A Dynamic Points
// Removal Benchmark in Point Cloud Maps", ITSC 2023): a ground-truth point counts as kept when
// the nearest map point lies within `tolerance` (0.05 m); SA = kept static / static,
// DA = removed dynamic / dynamic, AA = sqrt(SA * DA), HA = 2 SA DA / (SA + DA).
// The ground-truth set is the labelled scans transformed to the world frame, points beyond
// max_range (50 m, as the benchmark's extraction) dropped. With voxel > 0 both sets are taken on
// the voxel grid anchored at the origin: the ground truth becomes one point per voxel (dynamic
// when most of its points are moving), map points are snapped to voxel centres, so "within the
// tolerance" means "the map has a point in the same voxel" (for tolerance < voxel / 2).
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>
#include <riw/slam/map/voxel_grid.hpp>

#include <cstdint>
#include <vector>

namespace riw {
class ConfigReader;
}

namespace riw::slam {

struct MapEvalConfig {
  double tolerance = 0.05;  // m
  double voxel = 0.0;       // m; 0 = raw points (the benchmark as published)
  double max_range = 50.0;  // m from the sensor

  /// Keys: tolerance, voxel, max_range.
  void read(ConfigReader& section);
};

/// The labelled ground-truth point set, built scan by scan.
class GroundTruthMap {
 public:
  explicit GroundTruthMap(const MapEvalConfig& config = {});
  /// Adds a labelled scan (velodyne frame, labels required) seen at T_world_velo.
  void addScan(const PointCloud& scan_velo, const SE3& T_world_velo);
  /// The points (world frame) with dynamic = 1 for moving ones.
  PointCloud points() const;
  size_t numScans() const { return scans_; }

 private:
  MapEvalConfig config_;
  PointCloud raw_;                        // voxel == 0: every point
  VoxelHashMap index_;                    // voxel > 0: voxel -> slot
  std::vector<VoxelKey> keys_;            // per slot
  std::vector<uint32_t> moving_, still_;  // point counts per slot
  size_t scans_ = 0;
};

struct MapScores {
  size_t map_points = 0;
  size_t gt_static = 0, gt_dynamic = 0;
  size_t static_kept = 0, dynamic_removed = 0;
  double sa = 0, da = 0, aa = 0, ha = 0;  // fractions in [0, 1]
};

/// Scores `map` against ground truth points whose `dynamic` flags mark moving points.
MapScores scoreMap(const PointCloud& map, const PointCloud& ground_truth, const MapEvalConfig& config = {});

}  // namespace riw::slam
