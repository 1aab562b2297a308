#include <riw/core/error.hpp>
#include <riw/lidar_motion/static_check.hpp>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace riw::lidar_motion {

bool standsStill(const PointCloud& scan_t, const std::vector<uint32_t>& cluster, const std::vector<NeighbourScan>& neighbours,
                 const StaticCheckConfig& config) {
  if (cluster.size() < config.min_cluster_points || neighbours.size() < config.min_fits) return false;
  size_t fits = 0;
  for (const NeighbourScan& n : neighbours) {
    if (!n.scan || !n.index || n.dt == 0) return false;
    const ShiftFit fit =
        fitClusterShift(scan_t, cluster, *n.scan, n.index->get(), n.T_other_t, Eigen::Vector2f::Zero(), config.shift);
    if (!fit.converged) {
      if (std::abs(n.dt) <= 1) return false;
      continue;
    }
    if (fit.shift.norm() > std::min(config.max_speed * std::abs(n.dt), config.max_shift)) return false;
    ++fits;
  }
  if (fits < config.min_fits) return false;
  // A fit that stayed in place proves nothing along a direction no surface faces.
  const Eigen::Matrix2d moments = horizontalNormalMoments(scan_t, cluster, config.shift.max_cluster_points);
  return Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(moments, Eigen::EigenvaluesOnly).eigenvalues()(0) >=
         config.min_observability;
}

bool seenMoving(const PointCloud& scan_t, const std::vector<uint32_t>& points, const std::vector<NeighbourScan>& neighbours,
                const StaticCheckConfig& config) {
  std::vector<uint8_t> seen(points.size(), 0), consistent(points.size(), 0);
  for (const NeighbourScan& n : neighbours) {
    if (std::abs(n.dt) > 1) continue;  // the far ones serve the shift fits
    const std::vector<Evidence> e = seenThrough(scan_t, points, n, config.see_through);
    for (size_t k = 0; k < points.size(); ++k) {
      seen[k] |= e[k] == Evidence::kSeenThrough;
      consistent[k] |= e[k] == Evidence::kConsistent;
    }
  }
  size_t through = 0, judged = 0;
  for (size_t k = 0; k < points.size(); ++k) through += seen[k], judged += seen[k] || consistent[k];
  return through >= config.min_seen_through && through >= config.min_seen_through_share * static_cast<double>(judged);
}

bool largerThanACar(const PointCloud& scan_t, const std::vector<uint32_t>& cluster, const StaticCheckConfig& config) {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
  for (uint32_t i : cluster) lo = lo.cwiseMin(scan_t.xyz[i]), hi = hi.cwiseMax(scan_t.xyz[i]);
  const Eigen::Vector3f extent = hi - lo;
  return extent.head<2>().norm() > config.max_object_extent || extent.z() > config.max_object_height;
}

namespace {

/// The points of `cluster` that project into the pixels of instance `id`.
std::vector<uint32_t> pointsInMask(const PointCloud& scan, const std::vector<uint32_t>& cluster, const KittiCalibration& calib,
                                   const cv::Mat& ids, uint16_t id, int camera) {
  const Eigen::Matrix<float, 3, 4> P = (calib.P[camera] * calib.T_cam0_velo.matrix()).cast<float>();
  std::vector<uint32_t> out;
  for (uint32_t i : cluster) {
    const Eigen::Vector3f h = P.leftCols<3>() * scan.xyz[i] + P.col(3);
    if (!(h.z() > 0.f)) continue;
    const int x = static_cast<int>(std::lround(h.x() / h.z())), y = static_cast<int>(std::lround(h.y() / h.z()));
    if (x >= 0 && y >= 0 && x < ids.cols && y < ids.rows && ids.at<uint16_t>(y, x) == id) out.push_back(i);
  }
  return out;
}

}  // namespace

InstanceMasks dropStaticMasks(const InstanceMasks& masks, const MaskObjects& objects, const PointCloud& scan_t,
                              const KittiCalibration& calib, const std::vector<NeighbourScan>& neighbours,
                              const StaticCheckConfig& config, StaticCheckCounts* counts) {
  StaticCheckCounts local;
  StaticCheckCounts& n = counts ? *counts : local;
  n = {};
  InstanceMasks out = masks;
  if (neighbours.size() < config.min_fits || masks.ids.empty()) return out;
  if (config.camera < 0 || config.camera > 3) throw Error("dropStaticMasks: camera must be 0-3 (KITTI P0-P3)");
  for (const auto& [id, cluster] : objects) {
    if (!out.scores.count(id) || cluster.size() < config.min_cluster_points) continue;
    ++n.judged;
    if (largerThanACar(scan_t, cluster, config)) {
      ++n.structures;
      if (seenMoving(scan_t, pointsInMask(scan_t, cluster, calib, masks.ids, id, config.camera), neighbours, config)) continue;
    } else if (!standsStill(scan_t, cluster, neighbours, config)) {
      continue;
    }
    ++n.dropped;
    out.scores.erase(id);
    out.ids.setTo(0, out.ids == id);
  }
  return out;
}

ContextNeighbours::ContextNeighbours()
    : previous_(config_.motion.range_image, config_.projective), next_(config_.motion.range_image, config_.projective) {}

const std::vector<NeighbourScan>& ContextNeighbours::of(const SegmentationContext& ctx) {
  neighbours_.clear();
  indices_.clear();
  if (!ctx.scan || (!ctx.previous_scan && !ctx.next_scan)) return neighbours_;
  const PointCloud& scan = *ctx.scan;
  const std::vector<Eigen::Vector3f> source =
      usablePoints(scan, config_.alignment.min_range, config_.alignment.max_range, config_.alignment.source_voxel);
  std::optional<AlignmentTarget> target;  // for a neighbour without any predicted pose
  const std::optional<SE3> predicted = last_T_t_t1_;
  if (ctx.next_scan) {
    next_.reset(*ctx.next_scan);
    const SE3 T_t1_t = neighbourPose(next_, source, scan, target, ctx.T_t_t1, predicted, config_);
    last_T_t_t1_ = T_t1_t.inverse();
    neighbours_.push_back({ctx.next_scan, T_t1_t, 1.0, &next_.nearestRanges(config_.motion.min_filter_half_window),
                           &indices_.emplace_back(*ctx.next_scan)});
  }
  if (ctx.previous_scan) {
    previous_.reset(*ctx.previous_scan);
    std::optional<SE3> guess;
    if (predicted) guess = predicted->inverse();
    const SE3 T_tm1_t = neighbourPose(previous_, source, scan, target, ctx.T_t_tm1, guess, config_);
    if (!ctx.next_scan) last_T_t_t1_ = T_tm1_t;
    neighbours_.push_back({ctx.previous_scan, T_tm1_t, -1.0, &previous_.nearestRanges(config_.motion.min_filter_half_window),
                           &indices_.emplace_back(*ctx.previous_scan)});
  }
  addFarNeighbours(ctx);
  return neighbours_;
}

void ContextNeighbours::addFarNeighbours(const SegmentationContext& ctx) {
  if (!ctx.frame || !ctx.T_world_t) {
    kept_.clear();
    return;
  }
  const long t = static_cast<long>(*ctx.frame);
  if (!kept_.empty() && static_cast<long>(kept_.back().frame) >= t) kept_.clear();  // another pass, or out of order
  for (int offset : config_.far_offsets) {
    Kept* best = nullptr;
    long best_gap = config_.far_tolerance + 1;
    for (Kept& k : kept_) {
      const long gap = std::labs(t - offset - static_cast<long>(k.frame));
      if (gap < best_gap) best = &k, best_gap = gap;
    }
    if (!best || (!neighbours_.empty() && neighbours_.back().scan == &best->scan)) continue;  // two offsets, one scan
    neighbours_.push_back({&best->scan, best->T_world.inverse() * *ctx.T_world_t,
                           static_cast<double>(static_cast<long>(best->frame) - t), nullptr, &best->index});
  }
  const int horizon = config_.far_offsets.empty() ? 0 : *std::max_element(config_.far_offsets.begin(), config_.far_offsets.end());
  while (!kept_.empty() && static_cast<long>(kept_.front().frame) + horizon + config_.far_tolerance < t) kept_.pop_front();
  kept_.emplace_back(*ctx.frame, *ctx.scan, *ctx.T_world_t);
}

}  // namespace riw::lidar_motion
