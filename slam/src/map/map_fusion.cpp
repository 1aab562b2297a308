#include <riw/core/atomic_file.hpp>
#include <riw/core/config.hpp>
#include <riw/core/error.hpp>
#include <riw/core/timing.hpp>
#include <riw/slam/map/map_fusion.hpp>
#include <riw/slam/map/map_ground_height.hpp>
#include <riw/slam/map/removal_propagation.hpp>
#include <riw/slam/map/voxel_grid.hpp>

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>

namespace riw::slam {

void MapFusionConfig::read(ConfigReader& section) {
  section.get("resolution", resolution, 0.01, 10.0)
      .get("map_voxel", map_voxel, 0.01, 10.0)
      .get("max_range", max_range, 1.0, 1000.0)
      .get("min_range", min_range, 0.0, 100.0)
      .get("prob_hit", prob_hit, 0.5, 1.0)
      .get("prob_miss", prob_miss, 0.0, 0.5)
      .get("clamp_min", clamp_min, 0.0, 0.5)
      .get("clamp_max", clamp_max, 0.5, 1.0)
      .get("free_margin", free_margin, 0.0, 10.0)
      .get("ray_voxel", ray_voxel, 0.0, 10.0)
      .get("ground_without_rays", ground_without_rays)
      .get("full_resolution", full_resolution);
  ConfigReader g = section.section("ground");
  ground.read(g);
  ConfigReader v = section.section("visibility");
  visibility.read(v);
  ConfigReader m = section.section("moving");
  moving.read(m);
}

struct MapFusion::State {
  explicit State(const MapFusionConfig& c)
      : config(c),
        tree(c.resolution),
        visibility(c.visibility),
        moving(c.moving),
        accumulated_index(1 << 16),
        inv_map_voxel(static_cast<float>(1.0 / c.map_voxel)) {
    tree.setProbHit(c.prob_hit);
    tree.setProbMiss(c.prob_miss);
    tree.setClampingThresMin(c.clamp_min);
    tree.setClampingThresMax(c.clamp_max);
  }
  MapFusionConfig config;
  octomap::OcTree tree;
  VisibilityCheck visibility;
  MovingClusters moving;
  VoxelHashMap accumulated_index;                 // map voxel -> slot
  std::vector<Eigen::Vector3d> accumulated_sum;   // xyz sum per slot
  std::vector<double> accumulated_intensity;
  std::vector<uint32_t> accumulated_count;
  std::vector<uint32_t> accumulated_ground;       // points classified ground per slot
  PointCloud full_points;                         // full_resolution: every fused point ...
  std::vector<uint32_t> full_slot;                // ... and its map voxel's slot
  float inv_map_voxel;
  size_t scans = 0;
  bool movingEnabled() const { return config.visibility.enabled && config.moving.enabled; }

  void accumulate(const Eigen::Vector3f& p, float intensity, bool ground) {
    const uint32_t slot =
        accumulated_index.insert(packVoxelKey(voxelKeyOf(p, inv_map_voxel)), static_cast<uint32_t>(accumulated_sum.size()));
    if (slot == accumulated_sum.size()) {
      accumulated_sum.emplace_back(Eigen::Vector3d::Zero());
      accumulated_intensity.push_back(0);
      accumulated_count.push_back(0);
      accumulated_ground.push_back(0);
    }
    accumulated_ground[slot] += ground;
    accumulated_sum[slot] += p.cast<double>();
    accumulated_intensity[slot] += intensity;
    ++accumulated_count[slot];
    if (config.full_resolution) {
      full_points.push(p, intensity);
      full_slot.push_back(slot);
    }
  }
  /// A map voxel is ground when most of its points were classified ground.
  bool isGroundVoxel(size_t slot) const { return 2 * accumulated_ground[slot] > accumulated_count[slot]; }

  FusionInsertStats fuse(const PointCloud& scan, const Eigen::Vector3d& origin, const std::vector<uint8_t>& ground,
                         bool ground_without_rays);
};

MapFusion::MapFusion(const MapFusionConfig& config) {
  if (!(config.resolution > 0) || !(config.map_voxel > 0) || !(config.max_range > config.min_range))
    throw Error("MapFusion: resolution and map_voxel must be positive and max_range > min_range");
  s_ = std::make_unique<State>(config);
}
MapFusion::~MapFusion() = default;
MapFusion::MapFusion(MapFusion&&) noexcept = default;
MapFusion& MapFusion::operator=(MapFusion&&) noexcept = default;

FusionInsertStats MapFusion::insert(const PointCloud& scan_sensor, const SE3& T_world_sensor,
                                    const PointCloud* visibility_scan) {
  if (!T_world_sensor.translation().allFinite()) throw Error("MapFusion::insert: sensor origin is not finite");
  Stopwatch watch;
  const bool visibility = s_->config.visibility.enabled;
  std::vector<uint8_t> ground;
  if (s_->config.ground_without_rays || visibility) ground = classifyGround(scan_sensor, s_->config.ground);
  if (visibility) s_->visibility.addScan(visibility_scan ? *visibility_scan : scan_sensor, T_world_sensor);
  if (s_->movingEnabled()) {
    if (visibility_scan)
      s_->moving.addScan(*visibility_scan, T_world_sensor, classifyGround(*visibility_scan, s_->config.ground));
    else
      s_->moving.addScan(scan_sensor, T_world_sensor, ground);
  }
  // Keep one entry per input point (NaNs included) so the ground flags stay aligned.
  PointCloud world;
  world.xyz.resize(scan_sensor.size());
  const Eigen::Matrix3f R = T_world_sensor.rotation().cast<float>();
  const Eigen::Vector3f t = T_world_sensor.translation().cast<float>();
  for (size_t i = 0; i < scan_sensor.size(); ++i) world.xyz[i] = R * scan_sensor.xyz[i] + t;
  world.intensity = scan_sensor.intensity;
  FusionInsertStats stats = s_->fuse(world, T_world_sensor.translation(), ground, s_->config.ground_without_rays);
  stats.ms = watch.elapsedMs();
  return stats;
}

FusionInsertStats MapFusion::insertWorld(const PointCloud& scan, const Eigen::Vector3d& origin,
                                         const std::vector<uint8_t>& ground) {
  if (!ground.empty() && ground.size() != scan.size())
    throw Error("MapFusion::insertWorld: ground flags do not match the scan (" + std::to_string(ground.size()) + " vs " +
                std::to_string(scan.size()) + " points)");
  if (!origin.allFinite()) throw Error("MapFusion::insertWorld: sensor origin is not finite");
  Stopwatch watch;
  if (s_->config.visibility.enabled) s_->visibility.addScanWorld(scan, origin);
  if (s_->movingEnabled()) s_->moving.addScanWorld(scan, origin, ground);
  FusionInsertStats stats = s_->fuse(scan, origin, ground, true);
  stats.ms = watch.elapsedMs();
  return stats;
}

void MapFusion::addVisibilityScan(const PointCloud& scan_sensor, const SE3& T_world_sensor) {
  if (!T_world_sensor.translation().allFinite()) throw Error("MapFusion::addVisibilityScan: sensor origin is not finite");
  if (s_->config.visibility.enabled) s_->visibility.addScan(scan_sensor, T_world_sensor);
  if (s_->movingEnabled()) s_->moving.addScan(scan_sensor, T_world_sensor, classifyGround(scan_sensor, s_->config.ground));
}

FusionInsertStats MapFusion::State::fuse(const PointCloud& scan, const Eigen::Vector3d& origin,
                                         const std::vector<uint8_t>& ground, bool ground_without_rays) {
  FusionInsertStats stats;
  stats.input = scan.size();
  const Eigen::Vector3f o = origin.cast<float>();
  const float min_r2 = static_cast<float>(config.min_range * config.min_range);
  const float max_r2 = static_cast<float>(config.max_range * config.max_range);

  // One endpoint per octree leaf (the leaf centre), split into ray endpoints and ground leaves;
  // with ray_voxel > 0 only one ray per ray_voxel cell is cast (every leaf is still a hit).
  octomap::KeySet ray_keys, ground_keys;
  octomap::Pointcloud endpoints;
  const bool coarse_rays = config.ray_voxel > config.resolution;
  const float inv_ray_voxel = coarse_rays ? static_cast<float>(1.0 / config.ray_voxel) : 0.f;
  VoxelHashMap ray_cells(coarse_rays ? scan.size() / 8 + 16 : 16);
  for (size_t i = 0; i < scan.size(); ++i) {
    const Eigen::Vector3f& p = scan.xyz[i];
    if (!p.allFinite()) continue;
    const float r2 = (p - o).squaredNorm();
    if (r2 < min_r2 || r2 > max_r2) continue;
    octomap::OcTreeKey key;
    if (!tree.coordToKeyChecked(p.x(), p.y(), p.z(), key)) continue;
    ++stats.used;
    const bool is_ground = !ground.empty() && ground[i];
    accumulate(p, i < scan.intensity.size() ? scan.intensity[i] : 0.f, is_ground);
    if (is_ground && ground_without_rays) {
      ground_keys.insert(key);
    } else if (ray_keys.insert(key).second) {
      const uint32_t next = static_cast<uint32_t>(endpoints.size());
      if (!coarse_rays || ray_cells.insert(packVoxelKey(voxelKeyOf(p, inv_ray_voxel)), next) == next)
        endpoints.push_back(tree.keyToCoord(key));
    }
  }
  // Rays: leaves along each ray up to free_margin before its endpoint are observed free, the
  // endpoint leaves occupied (as OcTree::computeUpdate, with the margin); leaves that are
  // endpoints or ground in this scan are never marked free by it.
  // Free leaves are collected as packed keys, sorted and deduplicated (cheaper than a hash set
  // for the ~10^5-10^6 leaves a scan's rays cross).
  auto pack = [](const octomap::OcTreeKey& k) {
    return (static_cast<uint64_t>(k[0]) << 32) | (static_cast<uint64_t>(k[1]) << 16) | k[2];
  };
  auto unpack = [](uint64_t v) {
    return octomap::OcTreeKey(static_cast<uint16_t>(v >> 32), static_cast<uint16_t>(v >> 16), static_cast<uint16_t>(v));
  };
  std::vector<uint64_t> free_cells;
  octomap::KeyRay ray;
  const octomap::point3d origin_pt(o.x(), o.y(), o.z());
  const double margin = config.free_margin;
  for (const octomap::point3d& end : endpoints) {
    const octomap::point3d d = end - origin_pt;
    const double length = d.norm();
    if (length <= margin) continue;
    const octomap::point3d stop = origin_pt + d * static_cast<float>((length - margin) / length);
    if (tree.computeRayKeys(origin_pt, stop, ray))
      for (const octomap::OcTreeKey& k : ray) free_cells.push_back(pack(k));
  }
  std::sort(free_cells.begin(), free_cells.end());
  free_cells.erase(std::unique(free_cells.begin(), free_cells.end()), free_cells.end());
  // Each eager update refreshes its 16 ancestors; when that is more work than one pass over
  // the whole tree, update the leaves lazily and the inner nodes once afterwards.
  const size_t updates = free_cells.size() + ray_keys.size() + ground_keys.size();
  const bool lazy = updates * tree.getTreeDepth() > tree.size();
  for (const uint64_t v : free_cells) {
    const octomap::OcTreeKey k = unpack(v);
    if (!ground_keys.count(k) && !ray_keys.count(k)) tree.updateNode(k, false, lazy);
  }
  for (const octomap::OcTreeKey& k : ray_keys) tree.updateNode(k, true, lazy);
  for (const octomap::OcTreeKey& k : ground_keys)
    if (!ray_keys.count(k)) tree.updateNode(k, true, lazy);
  if (lazy) tree.updateInnerOccupancy();
  stats.rays = endpoints.size();
  stats.ground_leaves = ground_keys.size();
  ++scans;
  return stats;
}

PointCloud MapFusion::accumulatedMap() const {
  PointCloud out;
  out.reserve(s_->accumulated_sum.size());
  for (size_t v = 0; v < s_->accumulated_sum.size(); ++v)
    out.push((s_->accumulated_sum[v] / s_->accumulated_count[v]).cast<float>(),
             static_cast<float>(s_->accumulated_intensity[v] / s_->accumulated_count[v]));
  return out;
}

MapCleaning MapFusion::clean() const {
  const PointCloud all = accumulatedMap();
  MapCleaning out;
  std::vector<uint8_t> occupied(all.size());
  for (size_t i = 0; i < all.size(); ++i) occupied[i] = isOccupied(all.xyz[i].cast<double>());
  std::vector<uint8_t> dynamic;
  const VisibilityConfig& vc = s_->config.visibility;
  if (vc.enabled) {
    // Test the occupied non-ground points only (ground: grazing rays, see VisibilityConfig);
    // with ground_exempt_height, ground means ground-classified and low above the map's ground.
    const bool strict = vc.ground_exempt_height > 0 || vc.propagate_max_drop > 0;
    std::vector<float> height(strict ? all.size() : 0);
    if (strict) {
      GroundPlaneParams plane;
      plane.fit_plane = vc.ground_plane;
      const MapGroundHeight ground(all.xyz, vc.ground_cell, vc.ground_window_cells, plane);
      for (size_t i = 0; i < all.size(); ++i) height[i] = ground.heightAbove(all.xyz[i]);
    }
    const float exempt_height = static_cast<float>(vc.ground_exempt_height);
    std::vector<uint8_t> exempt(all.size()), skip(all.size());
    for (size_t i = 0; i < all.size(); ++i) {
      exempt[i] = !vc.test_ground && s_->isGroundVoxel(i) && (!(exempt_height > 0) || height[i] < exempt_height);
      skip[i] = !occupied[i] || exempt[i];
    }
    dynamic = s_->visibility.dynamicFlags(all.xyz, skip, &out.visibility);
    if (s_->movingEnabled()) {
      // Road under a moving car is not the car, classified ground or not (a road above the ego's
      // plane is not classified ground per scan).
      std::vector<uint8_t> moving_skip;
      const float clearance = static_cast<float>(s_->config.moving.min_height_above_ground);
      if (strict) {
        moving_skip.resize(all.size());
        for (size_t i = 0; i < all.size(); ++i) moving_skip[i] = skip[i] || height[i] < clearance;
      }
      const std::vector<uint8_t> moving =
          s_->moving.dynamicFlags(all.xyz, strict ? moving_skip : skip, s_->visibility, &out.moving);
      for (size_t i = 0; i < all.size(); ++i)
        if (moving[i] && !dynamic[i]) dynamic[i] = 1, ++out.visibility.removed;
      out.visibility.ms += out.moving.ms;
    }
    if (vc.propagate_max_drop > 0) {
      Stopwatch watch;
      const float max_height = static_cast<float>(vc.propagate_max_height);
      std::vector<uint8_t> eligible(all.size());
      for (size_t i = 0; i < all.size(); ++i) eligible[i] = !skip[i] && height[i] < max_height;
      out.visibility.propagated = propagateRemovalDown(
          all.xyz, eligible, dynamic, {s_->config.map_voxel, vc.propagate_max_drop, vc.propagate_radius_cells});
      out.visibility.ms += watch.elapsedMs();
    }
  }
  std::vector<uint8_t> kept(all.size());
  for (size_t i = 0; i < all.size(); ++i) {
    kept[i] = occupied[i] && (dynamic.empty() || !dynamic[i]);
    PointCloud& to = !occupied[i] ? out.octomap_removed : kept[i] ? out.cleaned : out.visibility_removed;
    to.push(all.xyz[i], all.intensity[i]);
  }
  // The full-resolution map keeps a fused point exactly when its voxel was kept.
  const PointCloud& full = s_->full_points;
  for (size_t i = 0; i < full.size(); ++i)
    if (kept[s_->full_slot[i]]) out.cleaned_full.push(full, i);
  return out;
}

PointCloud MapFusion::cleanedMap() const { return clean().cleaned; }

size_t MapFusion::numFullResolutionPoints() const { return s_->full_points.size(); }

PointCloud MapFusion::octomapCleanedMap() const {
  const PointCloud all = accumulatedMap();
  PointCloud out;
  out.reserve(all.size());
  for (size_t i = 0; i < all.size(); ++i)
    if (isOccupied(all.xyz[i].cast<double>())) out.push(all.xyz[i], all.intensity[i]);
  return out;
}

PointCloud MapFusion::visibilityRemoved() const { return clean().visibility_removed; }

std::optional<double> MapFusion::occupancy(const Eigen::Vector3d& p) const {
  const octomap::OcTreeNode* node = s_->tree.search(p.x(), p.y(), p.z());
  if (!node) return std::nullopt;
  return node->getOccupancy();
}

bool MapFusion::isOccupied(const Eigen::Vector3d& p) const {
  const octomap::OcTreeNode* node = s_->tree.search(p.x(), p.y(), p.z());
  return node && s_->tree.isNodeOccupied(node);
}

void MapFusion::writeOctree(const std::string& path) const {
  writeFileAtomic(
      path,
      [&](std::ostream& out) {
        if (!s_->tree.writeBinaryConst(out)) throwFileError(path, 0, "OctoMap could not write the octree");
      },
      true);
}

const octomap::OcTree& MapFusion::octree() const { return s_->tree; }
const VisibilityCheck& MapFusion::visibility() const { return s_->visibility; }
const MovingClusters& MapFusion::movingClusters() const { return s_->moving; }
size_t MapFusion::numScans() const { return s_->scans; }
size_t MapFusion::numVisibilityScans() const { return s_->visibility.numScans(); }
const MapFusionConfig& MapFusion::config() const { return s_->config; }

}  // namespace riw::slam
