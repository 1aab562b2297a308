#pragma once
// Scan-to-scan alignment for the motion test: point-to-plane ICP (Chen & Medioni 1992; the
// linearised update of Low 2004, Eq. 6) from a predicted pose. The see-through test compares
// ranges along rays, so the neighbour's pose must be right to a few centimetres at 50 m; the
// pipeline's constant-velocity prediction alone is not (it is off by a frame's acceleration).
// Huber weights keep the moving cars, a few percent of the points, from pulling the estimate.
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>
#include <riw/slam/lidar/kd_tree.hpp>

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace riw::lidar_motion {

struct ScanAlignmentConfig {
  double source_voxel = 1.2;         // m, downsampling of the aligned scan
  double target_voxel = 0.6;         // m, downsampling of the reference scan
  double max_range = 60.0;           // m; farther points are not used
  double min_range = 2.0;            // m; the ego car's own returns
  int normal_neighbours = 8;         // reference neighbours of a plane
  double max_plane_thickness = 0.15; // m, RMS distance to the plane of a usable neighbourhood
  double max_correspondence = 2.0;   // m, first iterations' gate ...
  double min_correspondence = 0.5;   // ... shrinking to this one
  double huber = 0.1;                // m
  int max_iterations = 10;
  double converged = 1e-3;           // |update| (m and rad) that ends the iterations
  size_t min_matches = 100;          // fewer: not ok, the initial pose is returned
};

struct ScanAlignment {
  SE3 T_target_source;  // source point p -> target frame: T * p
  bool ok = false;
  int iterations = 0;
  size_t matches = 0;      // plane matches of the last iteration
  double rms_residual = 0; // m, of those matches
};

/// The points of `scan` an alignment uses: finite, with a range in [min_range, max_range], the
/// first of each voxel.
std::vector<Eigen::Vector3f> usablePoints(const PointCloud& scan, double min_range, double max_range, double voxel);

/// The normal equations of one Gauss-Newton step of point-to-plane ICP with Huber weights,
/// shared by the k-d tree and the projective pairing.
struct PointToPlaneSystem {
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
  size_t matches = 0;
  double sum_sq = 0;
  /// Point q (already transformed) paired with plane (point p, unit normal n).
  void add(const Eigen::Vector3d& q, const Eigen::Vector3d& p, const Eigen::Vector3d& n, double huber);
};

/// Progress of the gate schedule at iteration `it` of `iterations`: 0 first, 1 from the half on.
inline double gateProgress(int it, int iterations) {
  return iterations > 1 ? std::min(1.0, it / (0.5 * iterations)) : 1.0;
}
/// The pairing gate (m) at a schedule progress s: geometric from max_correspondence (s = 0) to
/// min_correspondence (s = 1).
inline double correspondenceGate(double s, const ScanAlignmentConfig& config) {
  return config.max_correspondence * std::pow(config.min_correspondence / config.max_correspondence, s);
}

/// Runs ICP from `initial`: `pair(T, gate, system)` adds the pairs of every source point at pose
/// T, each step applies exp(xi) on the left, until |xi| < converged once the gate is final.
template <typename PairFn>
ScanAlignment iteratePointToPlane(const SE3& initial, const ScanAlignmentConfig& config, PairFn&& pair);

/// A reference scan prepared for alignments to it: downsampled points in a k-d tree, their
/// local planes fitted on first use (only the matched points ever need one).
class AlignmentTarget {
 public:
  AlignmentTarget(const PointCloud& target, const ScanAlignmentConfig& config = {});
  /// Aligns `source` (sensor frame) to the target starting from `initial` (= T_target_source).
  /// Not thread-safe (the plane cache).
  ScanAlignment align(const PointCloud& source, const SE3& initial) const;
  size_t size() const { return tree_.size(); }

 private:
  /// Unit normal of reference point j, zero when its neighbourhood is not a plane.
  const Eigen::Vector3f& normal(uint32_t j) const;

  ScanAlignmentConfig config_;
  slam::lidar::KdTree tree_;
  mutable std::vector<Eigen::Vector3f> normals_;
  mutable std::vector<uint8_t> fitted_;
};

template <typename PairFn>
ScanAlignment iteratePointToPlane(const SE3& initial, const ScanAlignmentConfig& config, PairFn&& pair) {
  ScanAlignment out;
  out.T_target_source = initial;
  SE3 T = initial;
  const int iterations = std::max(1, config.max_iterations);
  for (int it = 0; it < iterations; ++it) {
    const double s = gateProgress(it, iterations);
    PointToPlaneSystem system;
    pair(T, correspondenceGate(s, config), system);
    out.matches = system.matches;
    out.iterations = it + 1;
    if (system.matches < config.min_matches) return out;
    out.rms_residual = std::sqrt(system.sum_sq / static_cast<double>(system.matches));
    const Vector6d xi = system.H.ldlt().solve(-system.g);
    if (!xi.allFinite()) return out;
    T = SE3::exp(xi) * T;
    if (xi.norm() < config.converged && s >= 1.0) break;
  }
  out.T_target_source = T;
  out.ok = true;
  return out;
}

/// AlignmentTarget(target, config).align(source, initial).
ScanAlignment alignScans(const PointCloud& source, const PointCloud& target, const SE3& initial,
                         const ScanAlignmentConfig& config = {});

}  // namespace riw::lidar_motion
