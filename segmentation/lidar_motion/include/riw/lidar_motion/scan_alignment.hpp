#pragma once
// Scan-to-scan alignment for the motion test: point-to-plane ICP (Chen & Medioni 1992; the
// linearised update of Low 2004, Eq. 6) from a predicted pose. The see-through test compares
// ranges along rays, so the neighbour's pose must be right to a few centimetres at 50 m; the
// pipeline's constant-velocity prediction alone is not (it is off by a frame's acceleration).
// Huber weights keep the moving cars, a few percent of the points, from pulling the estimate.
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>
#include <riw/slam/lidar/kd_tree.hpp>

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
  double converged = 1e-4;           // |update| (m and rad) that ends the iterations
  size_t min_matches = 100;          // fewer: not ok, the initial pose is returned
};

struct ScanAlignment {
  SE3 T_target_source;  // source point p -> target frame: T * p
  bool ok = false;
  int iterations = 0;
  size_t matches = 0;      // plane matches of the last iteration
  double rms_residual = 0; // m, of those matches
};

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

/// AlignmentTarget(target, config).align(source, initial).
ScanAlignment alignScans(const PointCloud& source, const PointCloud& target, const SE3& initial,
                         const ScanAlignmentConfig& config = {});

}  // namespace riw::lidar_motion
