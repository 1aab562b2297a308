#include <riw/core/error.hpp>
#include <riw/slam/lidar/registration.hpp>
#include <riw/slam/map/map_ground_height.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace riw::slam {

namespace {
/// z = a x + b y + c as (a, b, c) of the PCA plane through the points (the LOAM plane fit);
/// false when they are (near) collinear or the plane is (near) vertical.
bool groundPlaneOf(const std::vector<Eigen::Vector3d>& points, Eigen::Vector3d& abc) {
  const lidar::PlaneFit fit = lidar::fitPlane(points, std::numeric_limits<double>::infinity());
  if (!fit.ok || !(std::abs(fit.normal.z()) > 1e-3)) return false;
  abc = Eigen::Vector3d(-fit.normal.x(), -fit.normal.y(), -fit.offset) / fit.normal.z();
  return true;
}

double planeZ(const Eigen::Vector3d& abc, const Eigen::Vector3f& p) { return abc(0) * p.x() + abc(1) * p.y() + abc(2); }
}  // namespace

uint64_t MapGroundHeight::cellKey(const Eigen::Vector3f& p) const {
  return packVoxelKey({static_cast<int32_t>(std::floor(p.x() * inv_cell_)),
                       static_cast<int32_t>(std::floor(p.y() * inv_cell_)), 0});
}

MapGroundHeight::MapGroundHeight(const std::vector<Eigen::Vector3f>& points, double cell, int window_cells,
                                 const GroundPlaneParams& params)
    : inv_cell_(static_cast<float>(1.0 / cell)), index_(points.size() / 4 + 16) {
  if (!(cell > 0) || window_cells < 0) throw Error("MapGroundHeight: cell must be positive, window_cells >= 0");
  std::vector<VoxelKey> keys;
  std::vector<Eigen::Vector3f> lowest;  // the lowest point of each cell
  for (const Eigen::Vector3f& p : points) {
    if (!p.allFinite()) continue;
    const uint32_t slot = index_.insert(cellKey(p), static_cast<uint32_t>(keys.size()));
    if (slot == keys.size()) {
      keys.push_back({static_cast<int32_t>(std::floor(p.x() * inv_cell_)),
                      static_cast<int32_t>(std::floor(p.y() * inv_cell_)), 0});
      lowest.push_back(p);
    }
    if (p.z() < lowest[slot].z()) lowest[slot] = p;
  }
  plane_.resize(keys.size());
  std::vector<Eigen::Vector3f> window;
  std::vector<Eigen::Vector3d> selected;
  for (size_t s = 0; s < keys.size(); ++s) {
    window.clear();
    float floor_z = std::numeric_limits<float>::infinity();
    for (int dx = -window_cells; dx <= window_cells; ++dx)
      for (int dy = -window_cells; dy <= window_cells; ++dy) {
        const uint32_t o = index_.find(packVoxelKey({keys[s].x + dx, keys[s].y + dy, 0}));
        if (o == VoxelHashMap::kNone) continue;
        window.push_back(lowest[o]);
        floor_z = std::min(floor_z, lowest[o].z());
      }
    const Eigen::Vector3d minimum(0.0, 0.0, floor_z);  // the window's minimum as a level plane
    Eigen::Vector3d abc = minimum;
    // Fit 0 takes the cells up to seed_band above the minimum, fits 1 and 2 those within
    // inlier_band of the previous plane (the second refit settles what the first moved).
    bool ok = params.fit_plane;
    for (int fit = 0; ok && fit < 3; ++fit) {
      selected.clear();
      for (const Eigen::Vector3f& p : window) {
        const double d = p.z() - planeZ(abc, p);
        if (fit == 0 ? d <= params.seed_band : std::abs(d) <= params.inlier_band) selected.push_back(p.cast<double>());
      }
      ok = static_cast<int>(selected.size()) >= params.min_cells && groundPlaneOf(selected, abc);
    }
    const bool level_enough = std::abs(abc(0)) <= params.max_slope && std::abs(abc(1)) <= params.max_slope;
    plane_[s] = ok && level_enough ? abc : minimum;
  }
}

float MapGroundHeight::heightAbove(const Eigen::Vector3f& p) const {
  const uint32_t s = p.allFinite() ? index_.find(cellKey(p)) : VoxelHashMap::kNone;
  if (s == VoxelHashMap::kNone) return std::numeric_limits<float>::infinity();
  return static_cast<float>(p.z() - planeZ(plane_[s], p));
}

}  // namespace riw::slam
