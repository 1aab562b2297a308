#include <riw/lidar_motion/static_check.hpp>

#include <Eigen/Eigenvalues>

#include <cmath>

namespace riw::lidar_motion {

bool standsStill(const PointCloud& scan_t, const std::vector<uint32_t>& cluster, const std::vector<NeighbourScan>& neighbours,
                 const StaticCheckConfig& config) {
  if (cluster.size() < config.min_cluster_points || neighbours.size() < config.min_fits) return false;
  for (const NeighbourScan& n : neighbours) {
    if (!n.scan || !n.index || n.dt == 0) return false;
    const ShiftFit fit =
        fitClusterShift(scan_t, cluster, *n.scan, n.index->get(), n.T_other_t, Eigen::Vector2f::Zero(), config.shift);
    if (!fit.converged || fit.shift.norm() > config.max_speed * std::abs(n.dt)) return false;
  }
  // A fit that stayed in place proves nothing along a direction no surface faces.
  const Eigen::Matrix2d moments = horizontalNormalMoments(scan_t, cluster, config.shift.max_cluster_points);
  return Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(moments, Eigen::EigenvaluesOnly).eigenvalues()(0) >=
         config.min_observability;
}

InstanceMasks dropStaticMasks(const InstanceMasks& masks, const MaskObjects& objects, const PointCloud& scan_t,
                              const std::vector<NeighbourScan>& neighbours, const StaticCheckConfig& config,
                              StaticCheckCounts* counts) {
  StaticCheckCounts local;
  StaticCheckCounts& n = counts ? *counts : local;
  n = {};
  InstanceMasks out = masks;
  if (neighbours.size() < config.min_fits) return out;
  for (const auto& [id, cluster] : objects) {
    if (!out.scores.count(id) || cluster.size() < config.min_cluster_points) continue;
    ++n.judged;
    if (!standsStill(scan_t, cluster, neighbours, config)) continue;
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
    neighbours_.push_back({ctx.next_scan, T_t1_t, 1.0, nullptr, &indices_.emplace_back(*ctx.next_scan)});
  }
  if (ctx.previous_scan) {
    previous_.reset(*ctx.previous_scan);
    std::optional<SE3> guess;
    if (predicted) guess = predicted->inverse();
    const SE3 T_tm1_t = neighbourPose(previous_, source, scan, target, ctx.T_t_tm1, guess, config_);
    if (!ctx.next_scan) last_T_t_t1_ = T_tm1_t;
    neighbours_.push_back({ctx.previous_scan, T_tm1_t, -1.0, nullptr, &indices_.emplace_back(*ctx.previous_scan)});
  }
  return neighbours_;
}

}  // namespace riw::lidar_motion
