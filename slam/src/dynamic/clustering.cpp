#include <riw/slam/dynamic/clustering.hpp>

namespace riw::slam {

VoxelClusterer::VoxelClusterer(const std::vector<Eigen::Vector3f>& xyz, const std::vector<uint32_t>& indices,
                               double tolerance)
    : table_(indices.size() / 2 + 16), point_voxel_(xyz.size(), VoxelHashMap::kNone) {
  const float inv = static_cast<float>(1.0 / tolerance);
  std::vector<uint32_t> count;
  for (uint32_t i : indices) {
    if (i >= xyz.size() || !xyz[i].allFinite()) continue;
    const VoxelKey k = voxelKeyOf(xyz[i], inv);
    const uint32_t id = table_.insert(packVoxelKey(k), static_cast<uint32_t>(voxel_keys_.size()));
    if (id == voxel_keys_.size()) {
      voxel_keys_.push_back(k);
      count.push_back(0);
    }
    point_voxel_[i] = id;
    ++count[id];
  }
  // Counting sort of the points by voxel (CSR layout).
  voxel_start_.assign(voxel_keys_.size() + 1, 0);
  for (size_t v = 0; v < count.size(); ++v) voxel_start_[v + 1] = voxel_start_[v] + count[v];
  voxel_points_.resize(voxel_start_.back());
  std::vector<uint32_t> fill(voxel_start_.begin(), voxel_start_.end() - 1);
  for (uint32_t i : indices)
    if (i < xyz.size() && point_voxel_[i] != VoxelHashMap::kNone) voxel_points_[fill[point_voxel_[i]]++] = i;
}

void VoxelClusterer::growFrom(uint32_t seed, std::vector<uint8_t>& visited, std::vector<uint32_t>& points) const {
  std::vector<uint32_t> stack{seed};
  visited[seed] = 1;
  while (!stack.empty()) {
    const uint32_t v = stack.back();
    stack.pop_back();
    points.insert(points.end(), voxel_points_.begin() + voxel_start_[v], voxel_points_.begin() + voxel_start_[v + 1]);
    const VoxelKey& k = voxel_keys_[v];
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const uint32_t n = table_.find(packVoxelKey({k.x + dx, k.y + dy, k.z + dz}));
          if (n == VoxelHashMap::kNone || visited[n]) continue;
          visited[n] = 1;
          stack.push_back(n);
        }
  }
}

std::vector<std::vector<uint32_t>> VoxelClusterer::clustersOf(const std::vector<uint32_t>& seeds) const {
  std::vector<uint8_t> visited(voxel_keys_.size(), 0);
  std::vector<std::vector<uint32_t>> clusters;
  for (uint32_t s : seeds) {
    if (s >= point_voxel_.size()) continue;
    const uint32_t v = point_voxel_[s];
    if (v == VoxelHashMap::kNone || visited[v]) continue;
    clusters.emplace_back();
    growFrom(v, visited, clusters.back());
  }
  return clusters;
}

std::vector<std::vector<uint32_t>> VoxelClusterer::allClusters(size_t min_points) const {
  std::vector<uint8_t> visited(voxel_keys_.size(), 0);
  std::vector<std::vector<uint32_t>> clusters;
  std::vector<uint32_t> points;
  for (uint32_t v = 0; v < voxel_keys_.size(); ++v) {
    if (visited[v]) continue;
    points.clear();
    growFrom(v, visited, points);
    if (points.size() >= min_points) clusters.push_back(points);
  }
  return clusters;
}

}  // namespace riw::slam
