#include <riw/lidar_motion/scan_motion.hpp>
#include <riw/slam/dynamic/clustering.hpp>

#include <algorithm>
#include <cmath>

namespace riw::lidar_motion {

std::vector<Evidence> seenThrough(const PointCloud& scan_t, const std::vector<uint32_t>& candidates,
                                  const NeighbourScan& other, const ScanMotionConfig& config) {
  std::vector<Evidence> flags(candidates.size(), Evidence::kUnknown);
  if (!other.scan || other.scan->empty()) return flags;
  slam::SphericalRangeImage image(config.range_image);
  for (const Eigen::Vector3f& p : other.scan->xyz) image.add(p);
  const Eigen::Matrix3f R = other.T_other_t.rotation().cast<float>();
  const Eigen::Vector3f t = other.T_other_t.translation().cast<float>();
  for (size_t k = 0; k < candidates.size(); ++k) {
    const Eigen::Vector3f q = R * scan_t.xyz[candidates[k]] + t;
    const auto pixel = image.project(q);
    if (!pixel) continue;
    const auto nearest = image.minRangeAround(pixel->row, pixel->col, config.min_filter_half_window);
    if (!nearest) continue;  // no return there: unknown, not free
    const double margin = std::max(config.see_through_margin, config.see_through_relative * pixel->range);
    if (*nearest > pixel->range + margin) flags[k] = Evidence::kSeenThrough;
    else if (*nearest > pixel->range - margin) flags[k] = Evidence::kConsistent;
  }
  return flags;
}

ScanMotion detectMovingClusters(const PointCloud& scan_t, const std::vector<NeighbourScan>& neighbours,
                                const ScanMotionConfig& config) {
  ScanMotion out;
  out.moving.assign(scan_t.size(), 0);
  const std::vector<uint8_t> ground = slam::classifyGround(scan_t, config.ground);
  std::vector<uint32_t> candidates;
  const float max_sq = static_cast<float>(config.max_range * config.max_range);
  for (uint32_t i = 0; i < scan_t.size(); ++i)
    if (!ground[i] && scan_t.xyz[i].allFinite() && scan_t.xyz[i].squaredNorm() < max_sq) candidates.push_back(i);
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
  const slam::VoxelClusterer clusterer(scan_t.xyz, candidates, config.cluster_tolerance);
  for (std::vector<uint32_t>& cluster : clusterer.allClusters(config.min_cluster_points)) {
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e9f), hi = -lo;
    size_t n_flagged = 0, n_observed = 0;
    for (uint32_t i : cluster) {
      lo = lo.cwiseMin(scan_t.xyz[i]);
      hi = hi.cwiseMax(scan_t.xyz[i]);
      n_flagged += evidence[i] == Evidence::kSeenThrough;
      n_observed += evidence[i] != Evidence::kUnknown;
    }
    const double diagonal = (hi - lo).head<2>().norm(), height = hi.z() - lo.z();
    const bool car_sized = diagonal >= config.min_extent && diagonal <= config.max_extent &&
                           height >= config.min_height && height <= config.max_height;
    const double share = n_observed ? static_cast<double>(n_flagged) / static_cast<double>(n_observed) : 0.0;
    if (!car_sized || n_flagged < config.min_flagged_points || share < config.min_flagged_share) continue;
    for (uint32_t i : cluster) out.moving[i] = 1;
    out.scores.push_back(static_cast<float>(share));
    out.clusters.push_back(std::move(cluster));
  }
  return out;
}

}  // namespace riw::lidar_motion
