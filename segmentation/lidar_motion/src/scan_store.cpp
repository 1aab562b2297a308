#include <riw/lidar_motion/scan_store.hpp>

#include <cstring>

namespace riw::lidar_motion {

ScanStore::ScanStore(const slam::RangeImageGeometry& geometry, ProjectiveAlignmentConfig config)
    : geometry_(geometry), config_(config) {}

ScanStore::Entry& ScanStore::hold(size_t frame, const PointCloud& scan, bool* kept) {
  const auto [it, inserted] = entries_.try_emplace(frame);
  Entry& entry = it->second;
  // Byte-wise, so NaN points compare equal to themselves.
  const bool same = !inserted && entry.scan.xyz.size() == scan.xyz.size() &&
                    (scan.xyz.empty() ||
                     std::memcmp(entry.scan.xyz.data(), scan.xyz.data(), scan.xyz.size() * sizeof(Eigen::Vector3f)) == 0);
  if (kept) *kept = same;
  if (same) return entry;
  recycle(entry);
  entry.T_world.reset();
  entry.T_this_previous.reset();
  entry.moving.clear();
  if (!spare_points_.empty()) {
    entry.scan.xyz = std::move(spare_points_.back());
    spare_points_.pop_back();
  }
  entry.scan.xyz.assign(scan.xyz.begin(), scan.xyz.end());  // within the recycled capacity
  return entry;
}

ScanStore::Entry* ScanStore::find(size_t frame) {
  const auto it = entries_.find(frame);
  return it == entries_.end() ? nullptr : &it->second;
}

NeighbourImage& ScanStore::image(Entry& entry) {
  if (!entry.image) {
    if (spare_images_.empty()) {
      entry.image = std::make_unique<NeighbourImage>(geometry_, config_);
    } else {
      entry.image = std::move(spare_images_.back());
      spare_images_.pop_back();
    }
    entry.image->reset(entry.scan);
  }
  return *entry.image;
}

void ScanStore::dropBefore(size_t frame) {
  while (!entries_.empty() && entries_.begin()->first < frame) {
    recycle(entries_.begin()->second);
    entries_.erase(entries_.begin());
  }
}

void ScanStore::clear() {
  for (auto& [frame, entry] : entries_) recycle(entry);
  entries_.clear();
}

void ScanStore::recycle(Entry& entry) {
  if (entry.image) spare_images_.push_back(std::move(entry.image));
  entry.index.reset();  // built again over the new points when first asked for
  if (entry.scan.xyz.capacity() > 0) spare_points_.push_back(std::move(entry.scan.xyz));
  entry.scan.xyz.clear();
}

}  // namespace riw::lidar_motion
