#pragma once
// Euclidean clustering (Rusu, "Semantic 3D Object Maps", 2009, sec. 4.2: points closer than a
// tolerance d belong to one cluster) approximated in O(n) on a voxel grid of size d: occupied
// voxels that touch (26-neighbourhood) are connected. Two points closer than d always lie in
// the same or touching voxels, so every Euclidean cluster is contained in one voxel cluster
// (voxel clusters may merge objects whose gap is between d and 2*sqrt(3)*d).
#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace riw::slam {

/// Voxel connectivity over a subset of points, built once per scan.
class VoxelClusterer {
 public:
  /// `indices` selects the points of `xyz` to cluster (non-finite ones are skipped).
  VoxelClusterer(const std::vector<Eigen::Vector3f>& xyz, const std::vector<uint32_t>& indices, double tolerance);

  /// The clusters (point indices, ascending within a cluster) that contain at least one of the
  /// seed points; each cluster is reported once. Seeds not among the clustered points are ignored.
  std::vector<std::vector<uint32_t>> clustersOf(const std::vector<uint32_t>& seeds) const;
  /// All clusters with at least min_points points.
  std::vector<std::vector<uint32_t>> allClusters(size_t min_points = 1) const;

  size_t numVoxels() const { return voxel_start_.empty() ? 0 : voxel_start_.size() - 1; }

 private:
  std::vector<uint32_t> growFrom(uint32_t voxel, std::vector<uint8_t>& visited) const;

  float inv_voxel_;
  std::vector<uint64_t> voxel_key_;     // packed key per voxel
  std::vector<uint32_t> voxel_start_;   // CSR offsets into voxel_points_
  std::vector<uint32_t> voxel_points_;  // point indices grouped by voxel
  std::vector<uint32_t> point_voxel_;   // voxel of each point of xyz (kNone when not clustered)
  std::vector<int32_t> voxel_coord_;    // 3 ints per voxel
  class Lookup;
  std::vector<uint64_t> table_keys_;
  std::vector<uint32_t> table_values_;
  size_t table_mask_ = 0;
  uint32_t findVoxel(int32_t x, int32_t y, int32_t z) const;
};

}  // namespace riw::slam
