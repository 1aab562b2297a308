#include <riw/core/error.hpp>
#include <riw/slam/map/removal_propagation.hpp>
#include <riw/slam/map/voxel_grid.hpp>

#include <cmath>

namespace riw::slam {

size_t propagateRemovalDown(const std::vector<Eigen::Vector3f>& points, const std::vector<uint8_t>& eligible,
                            std::vector<uint8_t>& removed, const PropagationParams& params) {
  if (eligible.size() != points.size() || removed.size() != points.size())
    throw Error("propagateRemovalDown: flags do not match the points");
  if (!(params.voxel > 0) || params.max_drop < 0 || params.radius_cells < 0)
    throw Error("propagateRemovalDown: voxel must be positive, max_drop and radius_cells >= 0");
  const float inv = static_cast<float>(1.0 / params.voxel);
  VoxelHashMap index(points.size() + 16);
  std::vector<VoxelKey> keys(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) continue;
    keys[i] = voxelKeyOf(points[i], inv);
    index.insert(packVoxelKey(keys[i]), static_cast<uint32_t>(i));
  }
  const std::vector<uint8_t> seeds = removed;
  const int steps = static_cast<int>(std::floor(params.max_drop * inv + 1e-6));
  const int r = params.radius_cells;
  size_t added = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    if (!seeds[i] || !points[i].allFinite()) continue;
    for (int dx = -r; dx <= r; ++dx)
      for (int dy = -r; dy <= r; ++dy)
        for (int dz = (dx == 0 && dy == 0) ? 1 : 0; dz <= steps; ++dz) {
          const uint32_t j = index.find(packVoxelKey({keys[i].x + dx, keys[i].y + dy, keys[i].z - dz}));
          if (j == VoxelHashMap::kNone || removed[j] || !eligible[j]) continue;
          removed[j] = 1;
          ++added;
        }
  }
  return added;
}

}  // namespace riw::slam
