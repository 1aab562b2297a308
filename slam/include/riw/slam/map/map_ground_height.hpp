#pragma once
// Local ground height of an accumulated map: the lowest map point in each xy cell, then the
// minimum over the (2 w + 1)^2 cells around it (the min-height grid of ground.hpp, on the world
// map instead of one scan). Used for a strict ground test: only voxels within a few cm of that
// height are road; wheels and bumpers 0.1-0.3 m above it are not (ERASOR, Lim et al., RA-L 2021,
// makes the same distinction between the ground and the bottom of dynamic objects).
#include <riw/slam/map/voxel_grid.hpp>

#include <Eigen/Core>
#include <vector>

namespace riw::slam {

class MapGroundHeight {
 public:
  /// points: world-frame map points (non-finite ones are ignored); cell: xy cell size (m);
  /// window_cells: neighbourhood radius w.
  MapGroundHeight(const std::vector<Eigen::Vector3f>& points, double cell, int window_cells);

  /// Height of p above the local ground (>= 0 for the map's own points; +inf without a cell).
  float heightAbove(const Eigen::Vector3f& p) const;

 private:
  uint64_t cellKey(const Eigen::Vector3f& p) const;
  float inv_cell_;
  int window_;
  VoxelHashMap index_;        // xy cell -> slot
  std::vector<float> local_;  // local ground height per slot
};

}  // namespace riw::slam
