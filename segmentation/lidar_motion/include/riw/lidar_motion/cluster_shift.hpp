#pragma once
// Moving clusters that no ray sees through. A car that creeps (0.2-1 m/s, a few cm per scan) or
// one the ego car follows leaves too little free space for the see-through test, but against the
// static world it shifts. A car-sized cluster of scan t is registered to the neighbour's points
// around it (point-to-plane ICP, translation in the ground plane); the shifts found
// against neighbours at time offsets dt must fit one constant velocity (d_k = v dt_k, least
// squares through the origin) and add up to a real displacement. A parked car seen from another
// place fits with a shift near zero whatever dt is; view-dependent slides do not grow with dt.
// This is the "cluster association" test of issue 13, done by registration rather than by
// matching centroids, which move with the visible part of a car.
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

namespace riw::lidar_motion {

struct ClusterShiftConfig {
  double min_displacement = 0.3;   // m: |v| x the largest |dt| among the agreeing fits
  double max_speed = 3.0;          // m per frame (108 km/h at 10 Hz): faster is no fit
  double search_margin = 1.5;      // m around the cluster's footprint in the neighbour
  double gate_start = 1.0;         // m: correspondence gate of the first ICP iteration ...
  double gate_end = 0.2;           // ... shrinking linearly to this one
  int iterations = 12;
  double damping = 0.01;           // x correspondences, added to the normal equations' diagonal
  double min_inlier_share = 0.5;   // cluster points within gate_end of the neighbour after the fit
  double residual_tolerance = 0.1; // m: |d_k - v dt_k| allowed, or ...
  double residual_relative = 0.3;  // ... this share of |v dt_k|, whichever is larger
  size_t min_agreeing_fits = 3;    // neighbours whose fits agree (kitti-mini 05, 07: a false cluster beside the ego car fits twice)
  size_t max_cluster_points = 300; // the cluster is strided down to this many points
  size_t min_cluster_points = 100; // fewer: too few surfaces to register
  // A shift along a direction that none of the cluster's surfaces faces is not observable: a
  // wall or a hedge seen through a moving window slides along itself as the ego car drives on
  // (kitti-mini 05: 1340 false points without this). Required: sum (n . u)^2 over the cluster's
  // horizontal surface normals n >= this share of the points, u the velocity's direction.
  double min_observability = 0.1;
};

/// How well a shift along `direction` (unit, x-y of scan t) is pinned down by the cluster's
/// surfaces: the mean of (n . u)^2 over its points' normals (PCA of their 10 nearest
/// neighbours), 0 for a flat wall along u, 1 for one facing u, 0.5 for a box corner at 45 deg.
double shiftObservability(const PointCloud& scan_t, const std::vector<uint32_t>& cluster, const Eigen::Vector2f& direction,
                          size_t max_points = 300);

/// The mean of n n^T over the cluster's (strided) points' horizontal normal parts: u^T M u is
/// shiftObservability along u, its smallest eigenvalue the observability of the worst direction
/// (0 for a lone wall, 0.5 for a box seen at a corner). Zero for fewer than 10 points.
Eigen::Matrix2d horizontalNormalMoments(const PointCloud& scan_t, const std::vector<uint32_t>& cluster,
                                        size_t max_points = 300);

/// A neighbour scan's points in ground-plane cells, to crop the points around a cluster fast.
class ColumnIndex {
 public:
  ColumnIndex(const PointCloud& scan, double cell_size = 1.0);
  /// Indices of the points inside the axis-aligned box [lo, hi] (neighbour frame).
  std::vector<uint32_t> inside(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) const;

 private:
  const PointCloud& scan_;
  double cell_;
  Eigen::Vector2f origin_;
  int cols_ = 0, rows_ = 0;
  std::vector<uint32_t> start_, points_;  // CSR: cell -> point indices
};

/// A scan's ColumnIndex, built when first asked for and kept: most keyframes have no car-sized
/// cluster left for the shift test, and a kept scan serves several keyframes.
class LazyColumnIndex {
 public:
  explicit LazyColumnIndex(const PointCloud& scan) : scan_(&scan) {}
  const ColumnIndex& get() {
    if (!index_) index_.emplace(*scan_);
    return *index_;
  }
  /// Forgets the index (the scan's points changed).
  void reset() { index_.reset(); }

 private:
  const PointCloud* scan_;
  std::optional<ColumnIndex> index_;
};

/// The fit of one cluster against one neighbour.
struct ShiftFit {
  bool converged = false;
  Eigen::Vector2f shift = Eigen::Vector2f::Zero();  // scan t's frame, x-y
  double inlier_share = 0;
};

/// Registers `cluster` (indices into scan_t) to the neighbour's points around it, starting from
/// `initial` (scan t's frame). T_other_t maps scan t into the neighbour's frame.
ShiftFit fitClusterShift(const PointCloud& scan_t, const std::vector<uint32_t>& cluster, const PointCloud& other,
                         const ColumnIndex& other_index, const SE3& T_other_t, const Eigen::Vector2f& initial,
                         const ClusterShiftConfig& config);

/// The least-squares velocity through the origin of shifts (dt, d): sum dt d / sum dt^2 (zero
/// without a shift at dt != 0).
Eigen::Vector2f fittedVelocity(const std::vector<std::pair<double, Eigen::Vector2f>>& shifts);

/// The constant velocity (m per frame, scan t's frame) that the shifts (dt, d) agree with, when
/// at least min_agreeing_fits agree and the displacement reaches min_displacement; else nullopt.
std::optional<Eigen::Vector2f> agreedVelocity(const std::vector<std::pair<double, Eigen::Vector2f>>& shifts,
                                              const ClusterShiftConfig& config);

}  // namespace riw::lidar_motion
