#include <riw/lidar_motion/scan_motion.hpp>
#include <riw/slam/dynamic/clustering.hpp>
#include <riw/slam/lidar/kd_tree.hpp>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <optional>

namespace riw::lidar_motion {

std::vector<Evidence> seenThrough(const PointCloud& scan_t, const std::vector<uint32_t>& candidates,
                                  const NeighbourScan& other, const ScanMotionConfig& config) {
  std::vector<Evidence> flags(candidates.size(), Evidence::kUnknown);
  if (!other.scan || other.scan->empty()) return flags;
  std::optional<slam::SphericalRangeImage> own;
  if (!other.nearest) {
    slam::SphericalRangeImage ranges(config.range_image);
    for (const Eigen::Vector3f& p : other.scan->xyz) ranges.add(p);
    own.emplace(ranges.minFiltered(config.min_filter_half_window));
  }
  const slam::SphericalRangeImage& image = other.nearest ? *other.nearest : *own;
  const Eigen::Matrix3f R = other.T_other_t.rotation().cast<float>();
  const Eigen::Vector3f t = other.T_other_t.translation().cast<float>();
  for (size_t k = 0; k < candidates.size(); ++k) {
    const Eigen::Vector3f q = R * scan_t.xyz[candidates[k]] + t;
    const auto pixel = image.project(q);
    if (!pixel) continue;
    const auto nearest = image.rangeAt(pixel->row, pixel->col);  // the window's nearest return
    if (!nearest) continue;  // no return there: unknown, not free
    const double margin = std::max(config.see_through_margin, config.see_through_relative * pixel->range);
    if (*nearest > pixel->range + margin) flags[k] = Evidence::kSeenThrough;
    else if (*nearest > pixel->range - margin) flags[k] = Evidence::kConsistent;
  }
  return flags;
}

namespace {

struct Extent {
  Eigen::Vector3f lo, hi;
  double diagonal = 0, height = 0;
};

Extent extentOf(const PointCloud& scan, const std::vector<uint32_t>& points) {
  Extent e;
  e.lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  e.hi = -e.lo;
  for (uint32_t i : points) {
    e.lo = e.lo.cwiseMin(scan.xyz[i]);
    e.hi = e.hi.cwiseMax(scan.xyz[i]);
  }
  if (!points.empty()) e.diagonal = (e.hi - e.lo).head<2>().norm(), e.height = e.hi.z() - e.lo.z();
  return e;
}

bool carSized(const Extent& e, const ScanMotionConfig& config) {
  return e.diagonal >= config.min_extent && e.diagonal <= config.max_extent && e.height >= config.min_height &&
         e.height <= config.max_height;
}

/// A car, or a person (narrower, but tall).
bool movableSized(const Extent& e, const ScanMotionConfig& config) {
  return carSized(e, config) || (e.diagonal >= config.person_min_extent && e.diagonal <= config.max_extent &&
                                 e.height >= config.person_min_height && e.height <= config.person_max_height);
}

/// The seen-through share of a car-sized point set that is moving, else nullopt.
std::optional<double> movingShare(const PointCloud& scan, const std::vector<uint32_t>& points,
                                  const std::vector<Evidence>& evidence, const ScanMotionConfig& config) {
  const Extent extent = extentOf(scan, points);
  if (!movableSized(extent, config)) return std::nullopt;
  const double min_share = carSized(extent, config) ? config.min_flagged_share : config.person_min_flagged_share;
  size_t flagged = 0, observed = 0;
  for (uint32_t i : points) {
    flagged += evidence[i] == Evidence::kSeenThrough;
    observed += evidence[i] != Evidence::kUnknown;
  }
  const double share = observed ? static_cast<double>(flagged) / static_cast<double>(observed) : 0.0;
  if (flagged < config.min_flagged_points || share < min_share) return std::nullopt;
  return share;
}

/// The neighbours with a time offset, nearest in time first; each one's column index is built
/// when the first cluster needs it (most scans have no car-sized cluster left for this test).
class ShiftNeighbours {
 public:
  ShiftNeighbours(const std::vector<NeighbourScan>& neighbours, bool enabled, size_t min_fits) {
    if (!enabled) return;
    for (const NeighbourScan& n : neighbours)
      if (n.scan && !n.scan->empty() && n.dt != 0) scans_.push_back(&n);
    if (scans_.size() < min_fits) scans_.clear();  // too few to agree: spare the fits
    std::stable_sort(scans_.begin(), scans_.end(),
                     [](const NeighbourScan* a, const NeighbourScan* b) { return std::abs(a->dt) < std::abs(b->dt); });
    for (const NeighbourScan* n : scans_) indices_.push_back(n->index ? n->index : &own_.emplace_back(*n->scan));
  }
  bool empty() const { return scans_.empty(); }
  size_t size() const { return scans_.size(); }
  const NeighbourScan& scan(size_t k) const { return *scans_[k]; }
  const ColumnIndex& index(size_t k) { return indices_[k]->get(); }

 private:
  std::vector<const NeighbourScan*> scans_;
  std::vector<LazyColumnIndex*> indices_;
  std::deque<LazyColumnIndex> own_;  // for the neighbours the caller keeps none of
};

/// Whether a cluster shifts at one velocity against the neighbours: each fit starts from the
/// velocity of the nearer ones, so a creeping car is followed out to the far neighbours.
bool shiftsAtOneVelocity(const PointCloud& scan_t, const std::vector<uint32_t>& cluster, ShiftNeighbours& n,
                         const ClusterShiftConfig& config) {
  if (cluster.size() < config.min_cluster_points) return false;
  // Most clusters are static (parked cars, bushes, posts): when the farthest neighbour in time
  // finds one, from no shift, less than min_displacement - residual_tolerance away, no velocity
  // through it reaches min_displacement within the tolerance. One fit instead of one per neighbour.
  const NeighbourScan& farthest = n.scan(n.size() - 1);
  const ShiftFit probe = fitClusterShift(scan_t, cluster, *farthest.scan, n.index(n.size() - 1), farthest.T_other_t,
                                         Eigen::Vector2f::Zero(), config);
  if (probe.converged && probe.shift.norm() < config.min_displacement - config.residual_tolerance) return false;
  std::vector<std::pair<double, Eigen::Vector2f>> shifts;
  for (size_t k = 0; k < n.size(); ++k) {
    const NeighbourScan& other = n.scan(k);
    const Eigen::Vector2f initial = fittedVelocity(shifts) * static_cast<float>(other.dt);
    const ShiftFit fit = fitClusterShift(scan_t, cluster, *other.scan, n.index(k), other.T_other_t, initial, config);
    if (fit.converged) shifts.emplace_back(other.dt, fit.shift);
  }
  const auto v = agreedVelocity(shifts, config);
  return v && shiftObservability(scan_t, cluster, v->normalized(), config.max_cluster_points) >= config.min_observability;
}

/// Whether at least config.track_overlap of a cluster's points (strided to at most 300) lie within
/// config.track_radius of the recently moving points.
bool carriesOn(const PointCloud& scan_t, const std::vector<uint32_t>& cluster, const slam::lidar::KdTree& recent,
               const ScanMotionConfig& config) {
  const size_t stride = std::max<size_t>(1, cluster.size() / 300);
  const auto gate = static_cast<float>(config.track_radius * config.track_radius);
  size_t near = 0, tried = 0;
  for (size_t k = 0; k < cluster.size(); k += stride, ++tried) {
    uint32_t index = 0;
    float sq = 0;
    near += recent.knn(scan_t.xyz[cluster[k]], 1, &index, &sq, gate) == 1;
  }
  return tried > 0 && static_cast<double>(near) >= config.track_overlap * static_cast<double>(tried);
}

/// The points that may move: finite, off the ground, within max_range.
std::vector<uint32_t> candidatePoints(const PointCloud& scan_t, const ScanMotionConfig& config) {
  const std::vector<uint8_t> ground = slam::classifyGround(scan_t, config.ground);
  std::vector<uint32_t> candidates;
  const float max_sq = static_cast<float>(config.max_range * config.max_range);
  for (uint32_t i = 0; i < scan_t.size(); ++i)
    if (!ground[i] && scan_t.xyz[i].allFinite() && scan_t.xyz[i].squaredNorm() < max_sq) candidates.push_back(i);
  return candidates;
}

/// The parts of a cluster larger than a car around `seeds` (some of its points): the seeds
/// clustered at patch_tolerance, each patch with the cluster's points in its footprint padded by
/// patch_padding. Patches of fewer than min_flagged_points seeds are dropped.
std::vector<std::vector<uint32_t>> partsAround(const PointCloud& scan_t, const std::vector<uint32_t>& cluster,
                                               const std::vector<uint32_t>& seeds, const ScanMotionConfig& config) {
  std::vector<std::vector<uint32_t>> parts;
  if (seeds.size() < config.min_flagged_points) return parts;
  const slam::VoxelClusterer patches(scan_t.xyz, seeds, config.patch_tolerance);
  for (const std::vector<uint32_t>& patch : patches.allClusters(config.min_flagged_points)) {
    const Extent e = extentOf(scan_t, patch);
    const Eigen::Array2f lo = e.lo.head<2>().array() - static_cast<float>(config.patch_padding);
    const Eigen::Array2f hi = e.hi.head<2>().array() + static_cast<float>(config.patch_padding);
    std::vector<uint32_t>& part = parts.emplace_back();
    for (uint32_t i : cluster) {
      const Eigen::Array2f p = scan_t.xyz[i].head<2>().array();
      if ((p >= lo).all() && (p <= hi).all()) part.push_back(i);
    }
  }
  return parts;
}

void accept(ScanMotion& out, std::vector<uint32_t>&& points, float score, bool tracked) {
  out.clusters.push_back(std::move(points));
  out.scores.push_back(score);
  out.tracked.push_back(tracked);
}

}  // namespace

ScanMotion detectMovingClusters(const PointCloud& scan_t, const std::vector<NeighbourScan>& neighbours,
                                const ScanMotionConfig& config, const std::vector<Eigen::Vector3f>& recently_moving) {
  ScanMotion out;
  out.moving.assign(scan_t.size(), 0);
  const std::vector<uint32_t> candidates = candidatePoints(scan_t, config);
  // Votes of the neighbours per candidate, then one verdict per point.
  std::vector<uint16_t> through(scan_t.size(), 0), consistent(scan_t.size(), 0);
  for (const NeighbourScan& n : neighbours) {
    const std::vector<Evidence> e = seenThrough(scan_t, candidates, n, config);
    for (size_t k = 0; k < candidates.size(); ++k) {
      through[candidates[k]] += e[k] == Evidence::kSeenThrough;
      consistent[candidates[k]] += e[k] == Evidence::kConsistent;
    }
  }
  std::vector<Evidence> evidence(scan_t.size(), Evidence::kUnknown);
  for (uint32_t i : candidates) {
    const double votes = through[i] + consistent[i];
    if (through[i] >= std::max<size_t>(1, config.min_see_through_votes) && through[i] >= config.min_vote_share * votes)
      evidence[i] = Evidence::kSeenThrough;
    else if (votes > 0)
      evidence[i] = Evidence::kConsistent;
  }
  ShiftNeighbours shift_neighbours(neighbours, config.shift_test, config.shift.min_agreeing_fits);
  std::optional<slam::lidar::KdTree> recent;
  if (!recently_moving.empty()) recent.emplace(recently_moving);
  const slam::VoxelClusterer clusterer(scan_t.xyz, candidates, config.cluster_tolerance);
  for (std::vector<uint32_t>& cluster : clusterer.allClusters(config.min_cluster_points)) {
    if (const auto share = movingShare(scan_t, cluster, evidence, config)) {
      accept(out, std::move(cluster), static_cast<float>(*share), false);
      continue;
    }
    const Extent extent = extentOf(scan_t, cluster);
    if (carSized(extent, config) && !shift_neighbours.empty() &&
        shiftsAtOneVelocity(scan_t, cluster, shift_neighbours, config.shift)) {
      accept(out, std::move(cluster), 0.5f, false);
      ++out.shifted_clusters;
      continue;
    }
    if (movableSized(extent, config) && recent && carriesOn(scan_t, cluster, *recent, config)) {
      accept(out, std::move(cluster), 0.5f, true);
      continue;
    }
    if (extent.diagonal <= config.max_extent) continue;
    // Larger than a car: a car touching a guard rail, a hedge or a parked car. The seen-through
    // points, clustered coarser, mark where a car left; each such patch with the cluster's
    // points around it (its footprint padded) is judged as a car of its own.
    std::vector<uint32_t> seen_through;
    for (uint32_t i : cluster)
      if (evidence[i] == Evidence::kSeenThrough) seen_through.push_back(i);
    for (std::vector<uint32_t>& part : partsAround(scan_t, cluster, seen_through, config))
      if (const auto share = movingShare(scan_t, part, evidence, config))
        accept(out, std::move(part), static_cast<float>(*share), false);
  }
  for (const std::vector<uint32_t>& c : out.clusters)
    for (uint32_t i : c) out.moving[i] = 1;
  return out;
}

size_t addTrackedClusters(const PointCloud& scan_t, const std::vector<Eigen::Vector3f>& moving_nearby,
                          const ScanMotionConfig& config, ScanMotion& motion) {
  if (moving_nearby.empty()) return 0;
  const slam::lidar::KdTree nearby(moving_nearby);
  const slam::VoxelClusterer clusterer(scan_t.xyz, candidatePoints(scan_t, config), config.cluster_tolerance);
  size_t added = 0;
  // Clusters larger than a car are not split here: around a tracked person the parts take in the
  // wall behind (kitti-mini 07: +485 true and +804 false moving points; 08: +760 false ones).
  for (std::vector<uint32_t>& cluster : clusterer.allClusters(config.min_cluster_points)) {
    if (std::any_of(cluster.begin(), cluster.end(), [&](uint32_t i) { return motion.moving[i] != 0; })) continue;
    if (!movableSized(extentOf(scan_t, cluster), config) || !carriesOn(scan_t, cluster, nearby, config)) continue;
    for (uint32_t i : cluster) motion.moving[i] = 1;
    accept(motion, std::move(cluster), 0.5f, true);
    ++added;
  }
  return added;
}

}  // namespace riw::lidar_motion
