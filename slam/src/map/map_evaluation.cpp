#include <riw/core/config.hpp>
#include <riw/core/error.hpp>
#include <riw/slam/map/map_evaluation.hpp>

#include <cmath>

namespace riw::slam {

void MapEvalConfig::read(ConfigReader& section) {
  section.get("tolerance", tolerance, 1e-4, 10.0).get("voxel", voxel, 0.0, 10.0).get("max_range", max_range, 1.0, 1000.0);
}

GroundTruthMap::GroundTruthMap(const MapEvalConfig& config) : config_(config), index_(1 << 16) {}

void GroundTruthMap::addScan(const PointCloud& scan, const SE3& T_world_velo) {
  if (!scan.hasLabels()) throw Error("GroundTruthMap: the scan has no labels");
  const Eigen::Matrix3f R = T_world_velo.rotation().cast<float>();
  const Eigen::Vector3f t = T_world_velo.translation().cast<float>();
  const float max_r2 = static_cast<float>(config_.max_range * config_.max_range);
  const float inv = config_.voxel > 0 ? static_cast<float>(1.0 / config_.voxel) : 0.f;
  for (size_t i = 0; i < scan.size(); ++i) {
    const Eigen::Vector3f& p = scan.xyz[i];
    if (!p.allFinite() || p.squaredNorm() > max_r2) continue;
    const Eigen::Vector3f w = R * p + t;
    const bool moving = isMovingClass(labelClass(scan.label[i]));
    if (config_.voxel <= 0) {
      raw_.push(w, i < scan.intensity.size() ? scan.intensity[i] : 0.f);
      raw_.dynamic.push_back(moving ? 1 : 0);
      continue;
    }
    const VoxelKey k = voxelKeyOf(w, inv);
    const uint32_t slot = index_.insert(packVoxelKey(k), static_cast<uint32_t>(keys_.size()));
    if (slot == keys_.size()) {
      keys_.push_back(k);
      moving_.push_back(0);
      still_.push_back(0);
    }
    (moving ? moving_ : still_)[slot]++;
  }
  ++scans_;
}

PointCloud GroundTruthMap::points() const {
  if (config_.voxel <= 0) return raw_;
  PointCloud out;
  out.reserve(keys_.size());
  const float voxel = static_cast<float>(config_.voxel);
  for (size_t s = 0; s < keys_.size(); ++s) {
    if (still_[s]) {
      out.push(voxelCenter(keys_[s], voxel), 0.f);
      out.dynamic.push_back(0);
    }
    if (moving_[s]) {
      out.push(voxelCenter(keys_[s], voxel), 1.f);
      out.dynamic.push_back(1);
    }
  }
  return out;
}

std::vector<uint32_t> GroundTruthMap::weights() const {
  if (config_.voxel <= 0) return std::vector<uint32_t>(raw_.size(), 1);
  std::vector<uint32_t> w;
  w.reserve(keys_.size());
  for (size_t s = 0; s < keys_.size(); ++s) {
    if (still_[s]) w.push_back(still_[s]);
    if (moving_[s]) w.push_back(moving_[s]);
  }
  return w;
}

MapScores scoreMap(const PointCloud& map, const GroundTruthMap& ground_truth, const MapEvalConfig& config) {
  return scoreMap(map, ground_truth.points(), config, ground_truth.weights());
}

MapScores scoreMap(const PointCloud& map, const PointCloud& gt, const MapEvalConfig& config,
                   const std::vector<uint32_t>& weights) {
  if (gt.dynamic.size() != gt.size()) throw Error("scoreMap: ground-truth points need dynamic flags");
  if (!weights.empty() && weights.size() != gt.size()) throw Error("scoreMap: one weight per ground-truth point");
  if (!(config.tolerance > 0)) throw Error("scoreMap: tolerance must be positive");
  MapScores s;
  s.map_points = map.size();
  // Hash grid of the map: voxel mode -> the map's voxels; raw mode -> cells of the tolerance size.
  const bool voxel_mode = config.voxel > 0;
  const double cell = voxel_mode ? config.voxel : config.tolerance;
  const float inv = static_cast<float>(1.0 / cell);
  VoxelHashMap grid(map.size() + 16);
  std::vector<uint32_t> next(map.size(), VoxelHashMap::kNone);  // chains of points per cell
  std::vector<uint32_t> head;
  for (size_t i = 0; i < map.size(); ++i) {
    if (!map.xyz[i].allFinite()) continue;
    const uint32_t c = grid.insert(packVoxelKey(voxelKeyOf(map.xyz[i], inv)), static_cast<uint32_t>(head.size()));
    if (c == head.size()) head.push_back(VoxelHashMap::kNone);
    next[i] = head[c];
    head[c] = static_cast<uint32_t>(i);
  }
  const float tol2 = static_cast<float>(config.tolerance * config.tolerance);
  auto kept = [&](const Eigen::Vector3f& p) {
    const VoxelKey k = voxelKeyOf(p, inv);
    if (voxel_mode) return grid.find(packVoxelKey(k)) != VoxelHashMap::kNone;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const uint32_t c = grid.find(packVoxelKey({k.x + dx, k.y + dy, k.z + dz}));
          if (c == VoxelHashMap::kNone) continue;
          for (uint32_t j = head[c]; j != VoxelHashMap::kNone; j = next[j])
            if ((map.xyz[j] - p).squaredNorm() <= tol2) return true;
        }
    return false;
  };
  for (size_t i = 0; i < gt.size(); ++i) {
    if (!gt.xyz[i].allFinite()) continue;
    const bool k = kept(gt.xyz[i]);
    const size_t w = weights.empty() ? 1 : weights[i];
    if (gt.dynamic[i]) {
      s.gt_dynamic += w;
      s.dynamic_removed += k ? 0 : w;
    } else {
      s.gt_static += w;
      s.static_kept += k ? w : 0;
    }
  }
  s.sa = s.gt_static ? static_cast<double>(s.static_kept) / static_cast<double>(s.gt_static) : 0.0;
  s.da = s.gt_dynamic ? static_cast<double>(s.dynamic_removed) / static_cast<double>(s.gt_dynamic) : 0.0;
  s.aa = std::sqrt(s.sa * s.da);
  s.ha = s.sa + s.da > 0 ? 2 * s.sa * s.da / (s.sa + s.da) : 0.0;
  return s;
}

}  // namespace riw::slam
