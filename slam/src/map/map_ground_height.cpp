#include <riw/core/error.hpp>
#include <riw/slam/map/map_ground_height.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace riw::slam {

uint64_t MapGroundHeight::cellKey(const Eigen::Vector3f& p) const {
  return packVoxelKey({static_cast<int32_t>(std::floor(p.x() * inv_cell_)),
                       static_cast<int32_t>(std::floor(p.y() * inv_cell_)), 0});
}

MapGroundHeight::MapGroundHeight(const std::vector<Eigen::Vector3f>& points, double cell, int window_cells)
    : inv_cell_(static_cast<float>(1.0 / cell)), window_(window_cells), index_(points.size() / 4 + 16) {
  if (!(cell > 0) || window_cells < 0) throw Error("MapGroundHeight: cell must be positive, window_cells >= 0");
  std::vector<VoxelKey> keys;
  std::vector<float> lowest;
  for (const Eigen::Vector3f& p : points) {
    if (!p.allFinite()) continue;
    const uint32_t slot = index_.insert(cellKey(p), static_cast<uint32_t>(keys.size()));
    if (slot == keys.size()) {
      keys.push_back({static_cast<int32_t>(std::floor(p.x() * inv_cell_)),
                      static_cast<int32_t>(std::floor(p.y() * inv_cell_)), 0});
      lowest.push_back(p.z());
    }
    lowest[slot] = std::min(lowest[slot], p.z());
  }
  local_.resize(keys.size());
  for (size_t s = 0; s < keys.size(); ++s) {
    float m = lowest[s];
    for (int dx = -window_; dx <= window_; ++dx)
      for (int dy = -window_; dy <= window_; ++dy) {
        const uint32_t o = index_.find(packVoxelKey({keys[s].x + dx, keys[s].y + dy, 0}));
        if (o != VoxelHashMap::kNone) m = std::min(m, lowest[o]);
      }
    local_[s] = m;
  }
}

float MapGroundHeight::heightAbove(const Eigen::Vector3f& p) const {
  const uint32_t s = p.allFinite() ? index_.find(cellKey(p)) : VoxelHashMap::kNone;
  if (s == VoxelHashMap::kNone) return std::numeric_limits<float>::infinity();
  return p.z() - local_[s];
}

}  // namespace riw::slam
