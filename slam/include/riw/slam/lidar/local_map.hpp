#pragma once
// The local map of LOAM's mapping stage (Zhang & Singh 2014, Sec. VI): edge and planar points in
// the world frame, bounded around the current pose. Stored as voxel maps (each voxel keeps at
// most N points, the first ones inserted, as KISS-ICP's map, Vizzo et al. 2023, Sec. III-D) with
// voxels beyond max_distance dropped. Each map has two k-d trees: the main tree over all points,
// rebuilt (after pruning far voxels) every `rebuild_every` insertions, and a small tree over the
// points accepted since, rebuilt at every insertion; a query merges both.

#include <Eigen/Core>
#include <memory>
#include <vector>

namespace riw::slam::lidar {

struct VoxelMapConfig {
  double voxel_size = 1.0;       // m
  int max_points_per_voxel = 8;
  double min_point_spacing = 0.0;  // m; a point closer than this to one in its voxel is skipped
};

struct LocalMapConfig {
  VoxelMapConfig edges{0.5, 4, 0.1};
  VoxelMapConfig planes{1.0, 8, 0.2};
  double max_distance = 80.0;  // m from the current position
  int rebuild_every = 8;       // insertions between rebuilds of the main trees
};

enum class MapLayer { Edges, Planes };

class LocalMap {
 public:
  explicit LocalMap(const LocalMapConfig& config = {});
  ~LocalMap();
  LocalMap(LocalMap&&) noexcept;
  LocalMap& operator=(LocalMap&&) noexcept;

  /// Adds world-frame points (each voxel keeps its first max_points_per_voxel). Every
  /// rebuild_every-th call also drops voxels farther than max_distance from `position` and
  /// rebuilds the main trees.
  void insert(const std::vector<Eigen::Vector3f>& edges, const std::vector<Eigen::Vector3f>& planes,
              const Eigen::Vector3d& position);
  void clear();
  bool empty() const { return size(MapLayer::Edges) + size(MapLayer::Planes) == 0; }
  size_t size(MapLayer layer) const;

  /// Up to k nearest map points of the layer within sqrt(max_sq_dist), nearest first; returns
  /// how many were written to `out` (room for k, k <= 16). Thread-safe (const).
  int nearest(MapLayer layer, const Eigen::Vector3f& query, int k, Eigen::Vector3f* out, float max_sq_dist) const;

 private:
  struct Layer;
  Layer& layer(MapLayer l) { return l == MapLayer::Edges ? *edges_ : *planes_; }
  const Layer& layer(MapLayer l) const { return l == MapLayer::Edges ? *edges_ : *planes_; }
  LocalMapConfig config_;
  std::unique_ptr<Layer> edges_, planes_;
  int insertions_ = 0;
};

}  // namespace riw::slam::lidar
