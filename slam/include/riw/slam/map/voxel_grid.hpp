#pragma once
// Voxel keys on a grid anchored at the origin (voxel i spans [i*s, (i+1)*s)), a flat
// open-addressing hash map from voxel keys to indices, and centroid voxel downsampling.
#include <riw/core/point_cloud.hpp>

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <vector>

namespace riw::slam {

/// Integer voxel coordinates; |x|,|y|,|z| < 2^20 (about 100 km at 0.1 m).
struct VoxelKey {
  int32_t x = 0, y = 0, z = 0;
  bool operator==(const VoxelKey& o) const { return x == o.x && y == o.y && z == o.z; }
};

inline VoxelKey voxelKeyOf(const Eigen::Vector3f& p, float inv_voxel) {
  return {static_cast<int32_t>(std::floor(p.x() * inv_voxel)), static_cast<int32_t>(std::floor(p.y() * inv_voxel)),
          static_cast<int32_t>(std::floor(p.z() * inv_voxel))};
}
/// Centre of voxel k for voxel size s.
inline Eigen::Vector3f voxelCenter(const VoxelKey& k, float voxel) {
  return {(static_cast<float>(k.x) + 0.5f) * voxel, (static_cast<float>(k.y) + 0.5f) * voxel,
          (static_cast<float>(k.z) + 0.5f) * voxel};
}
/// 21 bits per axis packed into 63 bits (bijective for |coordinate| < 2^20).
inline uint64_t packVoxelKey(const VoxelKey& k) {
  constexpr int64_t kOffset = int64_t{1} << 20;
  constexpr uint64_t kMask = (uint64_t{1} << 21) - 1;
  return ((static_cast<uint64_t>(k.x + kOffset) & kMask) << 42) | ((static_cast<uint64_t>(k.y + kOffset) & kMask) << 21) |
         (static_cast<uint64_t>(k.z + kOffset) & kMask);
}

/// Open-addressing (linear probing) map from packed voxel keys to uint32 values; far faster
/// than std::unordered_map for the 10^5 inserts per scan the filters and maps do.
class VoxelHashMap {
 public:
  static constexpr uint32_t kNone = 0xFFFFFFFFu;
  explicit VoxelHashMap(size_t expected = 1024);
  /// Value stored for key, or kNone.
  uint32_t find(uint64_t key) const;
  /// Inserts (key, value) when key is absent; returns the stored value (the old one if present).
  uint32_t insert(uint64_t key, uint32_t value);
  size_t size() const { return size_; }
  void clear();

 private:
  static uint64_t mix(uint64_t k) {
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdULL;
    k ^= k >> 33;
    return k;
  }
  void grow();
  std::vector<uint64_t> keys_;
  std::vector<uint32_t> values_;
  size_t size_ = 0, mask_ = 0;
};

/// Centroid voxel downsampling (one point per occupied voxel: mean xyz and intensity; label and
/// dynamic flag of the voxel's first point). Non-finite points are dropped. voxel <= 0 copies.
PointCloud voxelDownsample(const PointCloud& cloud, double voxel);

}  // namespace riw::slam
