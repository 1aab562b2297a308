#pragma once
// How much of a LiDAR scan is ground and how planar that ground is, measured the same way on
// real and synthetic scans (`riwslam scan-stats`). Two steps:
//  1. candidates: the min-height grid of dynamic/ground.hpp (points at most `height_threshold`
//     above the lowest point around them);
//  2. a robust plane per xy cell (`cell_size`, 2 m): least squares through the cell's
//     candidates (centroid + smallest eigenvector of their covariance), refit on the points
//     within `inlier_band` of the plane. A cell is ground when its plane is within
//     `max_tilt_deg` of horizontal; its points within the band are the ground points.
// The ground's roughness is the RMS of those points' distances to their cell's plane: sensor
// noise plus everything a 2 m plane does not explain (camber kinks, kerbs, relief, potholes).
#include <riw/core/point_cloud.hpp>
#include <riw/slam/dynamic/ground.hpp>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace riw::slam {

struct GroundStatsConfig {
  GroundConfig candidates = defaultCandidates();  // step 1 (sensor frame, z up)
  double cell_size = 2.0;       // m, xy cell of the local plane fit
  size_t min_cell_points = 10;  // cells with fewer candidates are not ground
  double inlier_band = 0.08;    // m, |distance to the cell plane| of a ground point
  int refits = 3;               // refits on the inliers after the first fit
  double max_tilt_deg = 20.0;   // steeper cell planes are walls or car sides, not ground
  double max_range = 50.0;      // m (xy); farther points are not analysed at all

  /// The candidate grid: a ground.hpp grid that also accepts ground well above the usual
  /// -1.0 m (a road rising a few percent ahead of the car), out to max_range.
  static GroundConfig defaultCandidates();
};

struct GroundStats {
  size_t points = 0;               // finite points within max_range
  size_t ground_points = 0;        // of those, on a ground cell's plane
  size_t cells = 0;                // ground cells
  double ground_share = 0;         // ground_points / points
  double residual_rms_m = 0;       // RMS distance of ground points to their cell's plane
  double cell_rms_median_m = 0;    // median over ground cells of the per-cell RMS
  double tilt_median_deg = 0;      // median angle of the ground cells' normals to sensor z
  std::vector<double> cell_rms_m;  // per ground cell (for aggregating over frames)
  std::vector<double> cell_tilt_deg;
  double residual_sum_sq = 0;      // sum of squared residuals (aggregation)
};

/// Per-point flags that groundStatistics can return.
enum GroundFlag : uint8_t { kNotGround = 0, kGround = 1, kNotAnalysed = 2 /* non-finite or beyond max_range */ };

/// Ground statistics of one scan (sensor frame, z up). Non-finite points are ignored. With
/// `flags`, also one GroundFlag per point.
GroundStats groundStatistics(const PointCloud& scan, const GroundStatsConfig& config = {},
                             std::vector<uint8_t>* flags = nullptr);

/// Pools several scans' statistics (shares and RMS over all points, medians over all cells).
GroundStats combineGroundStatistics(const std::vector<GroundStats>& frames);

}  // namespace riw::slam
