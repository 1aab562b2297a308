#pragma once
// The local map of LOAM's mapping stage (Zhang & Singh 2014, Sec. VI): edge and planar points in
// the world frame, bounded around the current pose. Stored as voxel maps (each voxel keeps at
// most N points, the first ones inserted, as KISS-ICP's map, Vizzo et al. 2023, Sec. III-D) with
// voxels beyond max_distance dropped; a k-d tree per map is rebuilt after every insertion.
#include <riw/slam/lidar/kd_tree.hpp>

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
};

class LocalMap {
 public:
  explicit LocalMap(const LocalMapConfig& config = {});
  ~LocalMap();
  LocalMap(LocalMap&&) noexcept;
  LocalMap& operator=(LocalMap&&) noexcept;

  /// Adds world-frame points, drops voxels farther than max_distance from `position` and
  /// rebuilds both k-d trees.
  void insert(const std::vector<Eigen::Vector3f>& edges, const std::vector<Eigen::Vector3f>& planes,
              const Eigen::Vector3d& position);
  void clear();
  bool empty() const { return edge_tree_.empty() && plane_tree_.empty(); }

  const KdTree& edges() const { return edge_tree_; }
  const KdTree& planes() const { return plane_tree_; }

 private:
  struct VoxelGrid;
  LocalMapConfig config_;
  std::unique_ptr<VoxelGrid> edge_grid_, plane_grid_;
  KdTree edge_tree_, plane_tree_;
};

}  // namespace riw::slam::lidar
