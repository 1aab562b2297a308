#pragma once
// Euclidean clustering (Rusu, "Semantic 3D Object Maps", 2009, sec. 4.2: points closer than a
// tolerance d belong to one cluster) approximated in O(n) on a voxel grid of size d: occupied
// voxels that touch (26-neighbourhood) are connected. Two points closer than d always lie in
// the same or touching voxels, so every Euclidean cluster is contained in one voxel cluster
// (voxel clusters may merge objects whose gap is between d and 2*sqrt(3)*d).
#include <riw/slam/map/voxel_grid.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace riw::slam {

/// Voxel connectivity over a subset of points, built once per scan.
class VoxelClusterer {
 public:
  /// `indices` selects the points of `xyz` to cluster (non-finite ones are skipped).
  VoxelClusterer(const std::vector<Eigen::Vector3f>& xyz, const std::vector<uint32_t>& indices, double tolerance);

  /// The clusters (point indices) that contain at least one of the seed points, each reported
  /// once. Seeds that are not among the clustered points are ignored.
  std::vector<std::vector<uint32_t>> clustersOf(const std::vector<uint32_t>& seeds) const;
  /// All clusters with at least min_points points.
  std::vector<std::vector<uint32_t>> allClusters(size_t min_points = 1) const;

  size_t numVoxels() const { return voxel_keys_.size(); }

 private:
  void growFrom(uint32_t voxel, std::vector<uint8_t>& visited, std::vector<uint32_t>& points) const;

  VoxelHashMap table_;                  // packed key -> voxel id
  std::vector<VoxelKey> voxel_keys_;    // key per voxel id
  std::vector<uint32_t> voxel_start_;   // CSR offsets into voxel_points_ (size voxels + 1)
  std::vector<uint32_t> voxel_points_;  // point indices grouped by voxel
  std::vector<uint32_t> point_voxel_;   // voxel id of each point of xyz, or VoxelHashMap::kNone
};

}  // namespace riw::slam
