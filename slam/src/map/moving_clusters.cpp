#include <riw/core/config.hpp>
#include <riw/core/error.hpp>
#include <riw/core/timing.hpp>
#include <riw/slam/map/moving_clusters.hpp>
#include <riw/slam/map/visibility_check.hpp>
#include <riw/slam/map/voxel_grid.hpp>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

namespace riw::slam {

void MovingClusterConfig::read(ConfigReader& section) {
  section.get("enabled", enabled)
      .get("voxel", voxel, 0.02, 2.0)
      .get("max_range", max_range, 1.0, 650.0)
      .get("min_range", min_range, 0.0, 100.0)
      .get("cluster_cell", cluster_cell, 0.05, 5.0)
      .get("min_points", min_points, 1, 100000)
      .get("min_length", min_length, 0.0, 100.0)
      .get("max_length", max_length, 0.0, 100.0)
      .get("max_width", max_width, 0.0, 100.0)
      .get("min_height", min_height, 0.0, 100.0)
      .get("max_height", max_height, 0.0, 100.0)
      .get("max_shape_diff", max_shape_diff, 0.0, 100.0)
      .get("static_shift", static_shift, 0.0, 100.0)
      .get("min_shift", min_shift, 0.0, 100.0)
      .get("max_shift", max_shift, 0.0, 1000.0)
      .get("inflate", inflate, 0.0, 10.0)
      .get("inflate_bottom", inflate_bottom, 0.0, 10.0)
      .get("min_height_above_ground", min_height_above_ground, 0.0, 10.0)
      .get("min_static_seen", min_static_seen, 1, 1000)
      .get("min_seen_points", min_seen_points, 1, 100000)
      .get("in_place_seen_fraction", in_place_seen_fraction, 0.0, 1.0)
      .get("max_occluded_fraction", max_occluded_fraction, 0.0, 1.0);
}

MovingClusters::MovingClusters(const MovingClusterConfig& config) : config_(config) {
  if (!(config.voxel > 0) || !(config.cluster_cell > 0) || !(config.max_range > config.min_range))
    throw Error("MovingClusters: voxel and cluster_cell must be positive and max_range > min_range");
}

namespace {

std::vector<Eigen::Vector3f> voxelCentroids(const std::vector<Eigen::Vector3f>& pts, float inv_voxel) {
  VoxelHashMap index(pts.size() / 4 + 16);
  std::vector<Eigen::Vector3f> sum;
  std::vector<int> count;
  for (const Eigen::Vector3f& p : pts) {
    const uint32_t slot = index.insert(packVoxelKey(voxelKeyOf(p, inv_voxel)), static_cast<uint32_t>(sum.size()));
    if (slot == sum.size()) sum.emplace_back(Eigen::Vector3f::Zero()), count.push_back(0);
    sum[slot] += p, ++count[slot];
  }
  for (size_t i = 0; i < sum.size(); ++i) sum[i] /= static_cast<float>(count[i]);
  return sum;
}

int findRoot(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

bool inside(const ClusterBox& b, const Eigen::Vector3f& p, float pad, float pad_bottom) {
  return p.x() >= b.lo.x() - pad && p.x() <= b.hi.x() + pad && p.y() >= b.lo.y() - pad && p.y() <= b.hi.y() + pad &&
         p.z() >= b.lo.z() - pad_bottom && p.z() <= b.hi.z() + pad;
}

std::array<float, 3> sortedExtent(const ClusterBox& b) {
  const Eigen::Vector3f e = b.hi - b.lo;
  std::array<float, 3> s{std::max(e.x(), e.y()), std::min(e.x(), e.y()), e.z()};
  return s;
}

// Horizontal shift tolerant of partial views: per axis the smallest of the face and centre shifts.
float partialShift(const ClusterBox& a, const ClusterBox& b) {
  float s2 = 0;
  for (int k = 0; k < 2; ++k) {
    const float lo = std::abs(a.lo[k] - b.lo[k]), hi = std::abs(a.hi[k] - b.hi[k]);
    const float c = std::abs(0.5f * (a.lo[k] + a.hi[k]) - 0.5f * (b.lo[k] + b.hi[k]));
    const float m = std::min({lo, hi, c});
    s2 += m * m;
  }
  return std::sqrt(s2);
}

}  // namespace

void MovingClusters::addScan(const PointCloud& scan, const SE3& T_world_sensor, const std::vector<uint8_t>& ground) {
  store(scan, T_world_sensor.rotation().cast<float>(), T_world_sensor.translation().cast<float>(),
        Eigen::Vector3f::Zero(), ground);
}

void MovingClusters::addScanWorld(const PointCloud& scan, const Eigen::Vector3d& origin,
                                  const std::vector<uint8_t>& ground) {
  const Eigen::Vector3f o = origin.cast<float>();
  store(scan, Eigen::Matrix3f::Identity(), o, o, ground);
}

void MovingClusters::store(const PointCloud& scan, const Eigen::Matrix3f& R, const Eigen::Vector3f& t,
                           const Eigen::Vector3f& sensor_offset, const std::vector<uint8_t>& ground) {
  const float min_r2 = static_cast<float>(config_.min_range * config_.min_range);
  const float max_r2 = static_cast<float>((config_.max_range + 2.0) * (config_.max_range + 2.0));
  std::vector<Eigen::Vector3f> pts;
  pts.reserve(scan.size() / 2);
  for (size_t i = 0; i < scan.size(); ++i) {
    if (i < ground.size() && ground[i]) continue;
    const Eigen::Vector3f p = scan.xyz[i] - sensor_offset;  // sensor frame
    if (!p.allFinite()) continue;
    const float r2 = p.squaredNorm();
    if (r2 < min_r2 || r2 > max_r2) continue;
    pts.push_back(R * p + t);
  }
  scans_.push_back(voxelCentroids(pts, static_cast<float>(1.0 / config_.voxel)));
  origins_.push_back(t);
}

std::vector<ClusterBox> MovingClusters::carClusters(size_t k, size_t* all_clusters) const {
  const std::vector<Eigen::Vector3f>& pts = scans_.at(k);
  const float inv_cell = static_cast<float>(1.0 / config_.cluster_cell);
  VoxelHashMap cells(pts.size() / 2 + 16);
  std::vector<VoxelKey> cell_keys;
  std::vector<uint32_t> point_cell(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    const VoxelKey key = voxelKeyOf(pts[i], inv_cell);
    const uint32_t c = cells.insert(packVoxelKey(key), static_cast<uint32_t>(cell_keys.size()));
    if (c == cell_keys.size()) cell_keys.push_back(key);
    point_cell[i] = c;
  }
  std::vector<int> parent(cell_keys.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (size_t c = 0; c < cell_keys.size(); ++c) {
    const VoxelKey& k0 = cell_keys[c];
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const uint32_t n = cells.find(packVoxelKey({k0.x + dx, k0.y + dy, k0.z + dz}));
          if (n == VoxelHashMap::kNone || n <= c) continue;
          const int a = findRoot(parent, static_cast<int>(c)), b = findRoot(parent, static_cast<int>(n));
          if (a != b) parent[std::max(a, b)] = std::min(a, b);
        }
  }
  std::vector<int> cluster_of(cell_keys.size(), -1);
  std::vector<ClusterBox> boxes;
  std::vector<uint8_t> truncated;
  const Eigen::Vector3f origin = origins_.at(k);
  const float limit2 = static_cast<float>(config_.max_range * config_.max_range);
  for (size_t i = 0; i < pts.size(); ++i) {
    const int root = findRoot(parent, static_cast<int>(point_cell[i]));
    int& id = cluster_of[root];
    if (id < 0) {
      id = static_cast<int>(boxes.size());
      boxes.push_back({pts[i], pts[i], Eigen::Vector3f::Zero(), 0, {}});
      truncated.push_back(0);
    }
    if ((pts[i] - origin).squaredNorm() > limit2) truncated[id] = 1;
    ClusterBox& b = boxes[id];
    b.lo = b.lo.cwiseMin(pts[i]), b.hi = b.hi.cwiseMax(pts[i]);
    b.centroid += pts[i], ++b.points;
    b.members.push_back(pts[i]);
  }
  if (all_clusters) *all_clusters = boxes.size();
  std::vector<ClusterBox> cars;
  for (size_t c = 0; c < boxes.size(); ++c) {
    ClusterBox& b = boxes[c];
    if (truncated[c]) continue;
    b.centroid /= static_cast<float>(b.points);
    const std::array<float, 3> e = sortedExtent(b);
    if (b.points >= config_.min_points && e[0] >= config_.min_length && e[0] <= config_.max_length &&
        e[1] <= config_.max_width && e[2] >= config_.min_height && e[2] <= config_.max_height)
      cars.push_back(std::move(b));
  }
  return cars;
}

MovingClusters::Departure MovingClusters::departure(const ClusterBox& a, size_t kb,
                                                   const VisibilityCheck& visibility) const {
  int seen = 0, occluded = 0, other = 0;  // other: seen through or no return
  for (const Eigen::Vector3f& p : a.members) {
    switch (visibility.observeScan(kb, p)) {
      case VisibilityCheck::Verdict::kSeen: ++seen; break;
      case VisibilityCheck::Verdict::kOccluded: ++occluded; break;
      case VisibilityCheck::Verdict::kThrough:
      case VisibilityCheck::Verdict::kNoReturn: ++other; break;
      default: break;
    }
  }
  const int total = seen + occluded + other;
  if (total < config_.min_seen_points) return Departure::kLeft;
  if (config_.max_occluded_fraction < 1.0 && occluded > config_.max_occluded_fraction * total) return Departure::kHidden;
  if (config_.in_place_seen_fraction < 1.0 && seen + other >= config_.min_seen_points &&
      seen >= config_.in_place_seen_fraction * (seen + other))
    return Departure::kStillThere;
  return Departure::kLeft;
}

std::vector<std::vector<ClusterBox>> MovingClusters::movingBoxes(const VisibilityCheck* visibility,
                                                                 MovingClusterStats* stats) const {
  if (visibility && visibility->numScans() != scans_.size())
    throw Error("MovingClusters::movingBoxes: the visibility check holds " + std::to_string(visibility->numScans()) +
                " scans, not " + std::to_string(scans_.size()));
  const size_t n = scans_.size();
  std::vector<std::vector<ClusterBox>> cars(n);
  std::vector<size_t> all(n, 0);
  tbb::parallel_for(size_t{0}, n, [&](size_t k) { cars[k] = carClusters(k, &all[k]); });
  std::vector<std::vector<uint8_t>> moving(n);
  size_t seen_in_place = 0, hidden = 0;
  for (size_t k = 0; k < n; ++k) moving[k].assign(cars[k].size(), 0);
  const float max_shift2 = static_cast<float>(config_.max_shift * config_.max_shift);
  const float shape = static_cast<float>(config_.max_shape_diff);
  for (size_t k = 0; k + 1 < n; ++k) {
    // Each direction: cluster a of one scan against the clusters of the other.
    for (int dir = 0; dir < 2; ++dir) {
      const size_t ka = dir == 0 ? k : k + 1, kb = dir == 0 ? k + 1 : k;
      for (size_t i = 0; i < cars[ka].size(); ++i) {
        const ClusterBox& a = cars[ka][i];
        const std::array<float, 3> ea = sortedExtent(a);
        float best = std::numeric_limits<float>::infinity();
        size_t best_j = 0;
        bool in_place = false;
        for (size_t j = 0; j < cars[kb].size(); ++j) {
          const ClusterBox& b = cars[kb][j];
          if ((a.centroid - b.centroid).head<2>().squaredNorm() > max_shift2) continue;
          const float s = partialShift(a, b);
          if (s <= config_.static_shift) in_place = true;  // any shape: something is in place
          const std::array<float, 3> eb = sortedExtent(b);
          if (std::abs(ea[0] - eb[0]) > shape || std::abs(ea[1] - eb[1]) > shape || std::abs(ea[2] - eb[2]) > shape)
            continue;
          if (s < best) best = s, best_j = j;
        }
        if (in_place || !std::isfinite(best) || best <= config_.min_shift) continue;
        // A static object that scan kb clustered differently is still seen where it was; one that
        // scan kb could not see may have stayed (moving_clusters.hpp).
        if (visibility) {
          const Departure d = departure(a, kb, *visibility);
          if (d != Departure::kLeft) {
            ++(d == Departure::kStillThere ? seen_in_place : hidden);
            continue;
          }
        }
        moving[ka][i] = 1, moving[kb][best_j] = 1;
      }
    }
  }
  std::vector<std::vector<ClusterBox>> out(n);
  MovingClusterStats s;
  s.scans = n;
  s.seen_in_place = seen_in_place;
  s.hidden = hidden;
  for (size_t k = 0; k < n; ++k) {
    s.clusters += all[k];
    s.car_clusters += cars[k].size();
    for (size_t i = 0; i < cars[k].size(); ++i)
      if (moving[k][i]) out[k].push_back(cars[k][i]);
    s.moving_clusters += out[k].size();
  }
  if (stats) *stats = s;
  return out;
}

std::vector<uint8_t> MovingClusters::dynamicFlags(const std::vector<Eigen::Vector3f>& points,
                                                  const std::vector<uint8_t>& skip, const VisibilityCheck& visibility,
                                                  MovingClusterStats* stats) const {
  if (!skip.empty() && skip.size() != points.size())
    throw Error("MovingClusters::dynamicFlags: skip flags do not match the points");
  if (visibility.numScans() != scans_.size())
    throw Error("MovingClusters::dynamicFlags: the visibility check holds " + std::to_string(visibility.numScans()) +
                " scans, not " + std::to_string(scans_.size()));
  Stopwatch watch;
  MovingClusterStats s;
  const std::vector<std::vector<ClusterBox>> boxes = movingBoxes(&visibility, &s);
  // Horizontal grid of the inflated boxes: cell -> (scan, box) entries.
  const float pad = static_cast<float>(config_.inflate), pad_bottom = static_cast<float>(config_.inflate_bottom);
  const float cell = 2.0f, inv_cell = 1.0f / cell;
  struct Entry {
    uint32_t scan, box;
  };
  VoxelHashMap grid(1024);
  std::vector<std::vector<Entry>> lists;
  for (size_t k = 0; k < boxes.size(); ++k)
    for (size_t b = 0; b < boxes[k].size(); ++b) {
      const ClusterBox& bx = boxes[k][b];
      const int x0 = static_cast<int>(std::floor((bx.lo.x() - pad) * inv_cell)),
                x1 = static_cast<int>(std::floor((bx.hi.x() + pad) * inv_cell));
      const int y0 = static_cast<int>(std::floor((bx.lo.y() - pad) * inv_cell)),
                y1 = static_cast<int>(std::floor((bx.hi.y() + pad) * inv_cell));
      for (int x = x0; x <= x1; ++x)
        for (int y = y0; y <= y1; ++y) {
          const uint32_t slot = grid.insert(packVoxelKey({x, y, 0}), static_cast<uint32_t>(lists.size()));
          if (slot == lists.size()) lists.emplace_back();
          lists[slot].push_back({static_cast<uint32_t>(k), static_cast<uint32_t>(b)});
        }
    }
  std::vector<uint8_t> dynamic(points.size(), 0);
  std::atomic<size_t> candidates{0}, removed{0};
  tbb::parallel_for(tbb::blocked_range<size_t>(0, points.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
    size_t cand = 0, rem = 0;
    std::vector<uint8_t> covered(boxes.size(), 0);
    std::vector<uint32_t> covering;
    for (size_t i = r.begin(); i != r.end(); ++i) {
      const Eigen::Vector3f& p = points[i];
      if ((!skip.empty() && skip[i]) || !p.allFinite()) continue;
      const uint32_t slot = grid.find(packVoxelKey(voxelKeyOf(Eigen::Vector3f(p.x(), p.y(), 0.f), inv_cell)));
      if (slot == VoxelHashMap::kNone) continue;
      covering.clear();
      for (const Entry& e : lists[slot])
        if (!covered[e.scan] && inside(boxes[e.scan][e.box], p, pad, pad_bottom))
          covered[e.scan] = 1, covering.push_back(e.scan);
      if (covering.empty()) continue;
      ++cand;
      int seen_static = 0;
      for (size_t k = 0; k < boxes.size() && seen_static < config_.min_static_seen; ++k)
        if (!covered[k] && visibility.observeScan(k, p) == VisibilityCheck::Verdict::kSeen) ++seen_static;
      if (seen_static < config_.min_static_seen) dynamic[i] = 1, ++rem;
      for (uint32_t k : covering) covered[k] = 0;
    }
    candidates += cand, removed += rem;
  });
  s.candidates = candidates;
  s.removed = removed;
  s.ms = watch.elapsedMs();
  if (stats) *stats = s;
  return dynamic;
}

}  // namespace riw::slam
