#include <riw/slam/lidar/voxel_filter.hpp>
#include <riw/slam/map/voxel_grid.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace riw::slam::lidar {

uint64_t voxelKey(const Eigen::Vector3f& p, float inv_voxel_size) {
  constexpr int64_t kOffset = 1 << 20;
  constexpr uint64_t kMask = (1u << 21) - 1;
  auto axis = [&](float v) {
    return static_cast<uint64_t>(static_cast<int64_t>(std::floor(v * inv_voxel_size)) + kOffset) & kMask;
  };
  return (axis(p.x()) << 42) | (axis(p.y()) << 21) | axis(p.z());
}

std::vector<uint32_t> voxelDownsampleIndices(const std::vector<Eigen::Vector3f>& points, double voxel_size,
                                             double min_range, double max_range) {
  const bool banded = min_range > 0.0 || max_range < std::numeric_limits<double>::infinity();
  const float lo = static_cast<float>(min_range * min_range);
  const float hi = max_range < std::numeric_limits<double>::infinity() ? static_cast<float>(max_range * max_range)
                                                                       : std::numeric_limits<float>::infinity();
  const auto inBand = [&](const Eigen::Vector3f& p) {
    const float r2 = p.squaredNorm();
    return r2 >= lo && r2 <= hi;  // false for NaN
  };
  std::vector<uint32_t> kept;
  if (voxel_size <= 0) {
    for (uint32_t i = 0; i < points.size(); ++i)
      if (!banded || inBand(points[i])) kept.push_back(i);
    return kept;
  }
  const float inv = static_cast<float>(1.0 / voxel_size);
  // The open-addressing map, not std::unordered_set (a node allocation per voxel); the output is
  // the same. It grows from a small table: a downsampled scan occupies a few thousand voxels.
  VoxelHashMap occupied(std::min<size_t>(points.size(), 4096));
  kept.reserve(std::min<size_t>(points.size(), 16384));
  for (size_t i = 0; i < points.size(); ++i) {
    if (banded && !inBand(points[i])) continue;
    const auto index = static_cast<uint32_t>(kept.size());
    if (occupied.insert(voxelKey(points[i], inv), index) == index) kept.push_back(static_cast<uint32_t>(i));
  }
  return kept;
}

std::vector<Eigen::Vector3f> voxelDownsample(const std::vector<Eigen::Vector3f>& points, double voxel_size,
                                             double min_range, double max_range) {
  std::vector<Eigen::Vector3f> out;
  for (uint32_t i : voxelDownsampleIndices(points, voxel_size, min_range, max_range)) out.push_back(points[i]);
  return out;
}

}  // namespace riw::slam::lidar
