#pragma once
// Point-wise map cleaning scores of the DynamicMap_Benchmark (Zhang et al., "A Dynamic Points
// Removal Benchmark in Point Cloud Maps", ITSC 2023): a ground-truth point counts as kept when
// the nearest map point lies within `tolerance` (0.05 m); SA = kept static / static,
// DA = removed dynamic / dynamic, AA = sqrt(SA * DA), HA = 2 SA DA / (SA + DA).
// The ground-truth set is the labelled scans transformed to the world frame, points beyond
// max_range (50 m, as the benchmark's extraction) dropped. With voxel > 0 (for maps that are
// voxel-downsampled) both sets are taken on the voxel grid anchored at the origin: a ground-truth
// point counts as kept when the map has a point in the same voxel (for tolerance < voxel / 2 this
// is the nearest-neighbour test on voxel centres). Scores stay point-wise: the ground truth is
// stored per voxel as its number of static and of moving points, and each voxel's points count
// as kept or removed together.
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
  /// The points (world frame) with dynamic = 1 for moving ones; with voxel > 0, one static
  /// and/or one moving point per voxel at its centre, standing for weights() points.
  PointCloud points() const;
  /// How many ground-truth points each entry of points() stands for (all 1 for raw points).
  std::vector<uint32_t> weights() const;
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

/// Scores `map` against ground-truth points whose `dynamic` flags mark moving points; `weights`
/// (empty = all 1) says how many points each ground-truth entry stands for.
MapScores scoreMap(const PointCloud& map, const PointCloud& ground_truth, const MapEvalConfig& config = {},
                   const std::vector<uint32_t>& weights = {});
/// Scores a map against a GroundTruthMap built with the same config.
MapScores scoreMap(const PointCloud& map, const GroundTruthMap& ground_truth, const MapEvalConfig& config);

}  // namespace riw::slam
