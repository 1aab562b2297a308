#pragma once
// LiDAR scan preprocessing: invalid/out-of-range point removal, dynamic-point removal, ring
// index and per-point acquisition time. Pure functions on riw::PointCloud; no PCL here.
#include <riw/core/point_cloud.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace riw::slam::lidar {

struct PreprocessConfig {
  double min_range = 3.0;    // m; KITTI's HDL-64 sees the ego car within ~2.5 m
  double max_range = 100.0;  // m
  bool drop_dynamic = true;  // drop points whose `dynamic` flag is set
};

/// Ring (scan line) assignment.
struct RingConfig {
  /// "auto": from point order when it yields a plausible ring count, else from elevation;
  /// "order": a new ring starts where the azimuth wraps (KITTI's HDL-64 files are in ring order);
  /// "elevation": uniform bins of the vertical angle between fov_down and fov_up.
  std::string mode = "auto";
  int num_rings = 64;
  double fov_up_deg = 2.0;
  double fov_down_deg = -24.9;
};

/// Per-point time as a fraction of the sweep, from the azimuth. The sensor turns in
/// `direction` (+1: azimuth atan2(y, x) increases with time, -1: decreases) and the sweep
/// starts at `start_azimuth_deg`; time s in [0, 1). The scan's pose refers to s = reference.
struct SweepTimeConfig {
  int direction = -1;
  double start_azimuth_deg = 180.0;
  double reference = 0.5;
};

/// A scan ready for feature extraction: points grouped by ring, each ring in acquisition order.
struct RingScan {
  std::vector<Eigen::Vector3f> points;
  std::vector<float> time;           // sweep fraction s in [0, 1)
  std::vector<uint32_t> ring_begin;  // ring r is [ring_begin[r], ring_begin[r + 1])
  size_t numRings() const { return ring_begin.empty() ? 0 : ring_begin.size() - 1; }
};

/// Sets `dynamic` for every point whose SemanticKITTI class is a moving class (252-259).
/// Leaves the cloud untouched when it has no labels. Returns the number of flagged points.
size_t markMovingFromLabels(PointCloud& cloud);

/// Keeps finite points with min_range <= |p| <= max_range (and not dynamic when
/// drop_dynamic), preserving order. Labels/flags are not copied (the result is geometry only).
std::vector<Eigen::Vector3f> filterPoints(const PointCloud& cloud, const PreprocessConfig& config);

/// Ring index per point (in input order), -1 for points outside the vertical field of view.
/// `points` must be in sensor order for mode "order". Reports the ring count used and whether
/// the rings came from the point order (then each ring is in acquisition order already).
std::vector<int> computeRings(const std::vector<Eigen::Vector3f>& points, const RingConfig& config,
                              int* num_rings = nullptr, bool* from_order = nullptr);

/// Sweep fraction of a point from its azimuth.
float sweepTime(const Eigen::Vector3f& p, const SweepTimeConfig& config);

/// Groups points by ring (stable within a ring for "order"; sorted by sweep time otherwise).
RingScan buildRingScan(const std::vector<Eigen::Vector3f>& points, const RingConfig& ring_config,
                       const SweepTimeConfig& time_config);

}  // namespace riw::slam::lidar
