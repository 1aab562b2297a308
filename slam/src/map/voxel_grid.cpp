#include <riw/slam/map/voxel_grid.hpp>

namespace riw::slam {

namespace {
constexpr uint64_t kEmpty = ~uint64_t{0};  // never produced by packVoxelKey (bit 63 is 0)
size_t tableSizeFor(size_t expected) {
  size_t n = 16;
  while (n < 2 * expected) n <<= 1;
  return n;
}
}  // namespace

VoxelHashMap::VoxelHashMap(size_t expected) {
  const size_t n = tableSizeFor(expected);
  keys_.assign(n, kEmpty);
  values_.assign(n, kNone);
  mask_ = n - 1;
}

uint32_t VoxelHashMap::find(uint64_t key) const {
  for (size_t i = mix(key) & mask_;; i = (i + 1) & mask_) {
    if (keys_[i] == key) return values_[i];
    if (keys_[i] == kEmpty) return kNone;
  }
}

uint32_t VoxelHashMap::insert(uint64_t key, uint32_t value) {
  if (2 * (size_ + 1) > keys_.size()) grow();
  for (size_t i = mix(key) & mask_;; i = (i + 1) & mask_) {
    if (keys_[i] == key) return values_[i];
    if (keys_[i] == kEmpty) {
      keys_[i] = key;
      values_[i] = value;
      ++size_;
      return value;
    }
  }
}

void VoxelHashMap::clear() {
  std::fill(keys_.begin(), keys_.end(), kEmpty);
  size_ = 0;
}

void VoxelHashMap::grow() {
  std::vector<uint64_t> old_keys = std::move(keys_);
  std::vector<uint32_t> old_values = std::move(values_);
  keys_.assign(old_keys.size() * 2, kEmpty);
  values_.assign(old_keys.size() * 2, kNone);
  mask_ = keys_.size() - 1;
  size_ = 0;
  for (size_t i = 0; i < old_keys.size(); ++i)
    if (old_keys[i] != kEmpty) insert(old_keys[i], old_values[i]);
}

PointCloud voxelDownsample(const PointCloud& cloud, double voxel) {
  if (voxel <= 0) return cloud;
  const float inv = static_cast<float>(1.0 / voxel);
  VoxelHashMap index(cloud.size() / 2 + 16);
  std::vector<Eigen::Vector3d> sum;
  std::vector<double> sum_intensity;
  std::vector<uint32_t> count, first;
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud.xyz[i];
    if (!p.allFinite()) continue;
    const uint32_t id = index.insert(packVoxelKey(voxelKeyOf(p, inv)), static_cast<uint32_t>(sum.size()));
    if (id == sum.size()) {
      sum.emplace_back(Eigen::Vector3d::Zero());
      sum_intensity.push_back(0.0);
      count.push_back(0);
      first.push_back(static_cast<uint32_t>(i));
    }
    sum[id] += p.cast<double>();
    sum_intensity[id] += i < cloud.intensity.size() ? cloud.intensity[i] : 0.f;
    ++count[id];
  }
  PointCloud out;
  out.reserve(sum.size());
  const bool labels = cloud.hasLabels();
  const bool dynamic = cloud.dynamic.size() == cloud.size() && !cloud.dynamic.empty();
  for (size_t v = 0; v < sum.size(); ++v) {
    out.push((sum[v] / count[v]).cast<float>(), static_cast<float>(sum_intensity[v] / count[v]));
    if (labels) out.label.push_back(cloud.label[first[v]]);
    if (dynamic) out.dynamic.push_back(cloud.dynamic[first[v]]);
  }
  return out;
}

}  // namespace riw::slam
