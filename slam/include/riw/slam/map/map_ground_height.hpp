#pragma once
// Local ground height of an accumulated map, for a strict ground test: only voxels within a few
// cm of the road are road; wheels and bumpers 0.1-0.3 m above it are not (ERASOR, Lim et al.,
// RA-L 2021, makes the same distinction between the ground and the bottom of dynamic objects).
//
// Each xy cell keeps its lowest map point. The ground at a cell is a plane fitted to the lowest
// points of the (2 w + 1)^2 cells around it (R-GPF-like: ERASOR Sec. IV-B fits a plane to the
// lowest points of a bin; the fit is lidar::fitPlane's PCA): on a road with grade, camber and micro-relief the window's minimum
// lies 5-10 cm below the road at the window's centre, so a minimum would call the road "above
// the ground". The fit starts from the cells near the window's minimum and refits on the cells
// within `inlier_band` of the plane, which drops car bottoms and kerb tops; with fewer than
// `min_cells` inliers or a slope steeper than `max_slope` the window's minimum is used.
#include <riw/slam/map/voxel_grid.hpp>

#include <Eigen/Core>
#include <vector>

namespace riw::slam {

struct GroundPlaneParams {
  bool fit_plane = true;      // false: the window's minimum (no plane)
  float seed_band = 0.25f;    // m above the window's minimum: the first fit's cells
  float inlier_band = 0.08f;  // m from the plane: the refit's cells
  int min_cells = 6;          // fewer inliers: the window's minimum
  float max_slope = 0.25f;    // steeper planes (|dz/dx|, |dz/dy|): the window's minimum
};

class MapGroundHeight {
 public:
  /// points: world-frame map points (non-finite ones are ignored); cell: xy cell size (m);
  /// window_cells: neighbourhood radius w.
  MapGroundHeight(const std::vector<Eigen::Vector3f>& points, double cell, int window_cells,
                  const GroundPlaneParams& plane = {});

  /// Height of p above the local ground (+inf without a cell; may be negative below the plane).
  float heightAbove(const Eigen::Vector3f& p) const;

 private:
  uint64_t cellKey(const Eigen::Vector3f& p) const;
  float inv_cell_;
  VoxelHashMap index_;                 // xy cell -> slot
  std::vector<Eigen::Vector3d> plane_;  // per slot: z = a x + b y + c as (a, b, c), world frame
};

}  // namespace riw::slam
