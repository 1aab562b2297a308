#pragma once
// A neighbour scan as a spherical range image that serves both steps of the motion test: the
// see-through test reads its ranges, and point-to-plane ICP of scan t against it pairs points by
// projective data association (each point of scan t goes to the pixel it projects to, as in
// KinectFusion, Newcombe et al. 2011, Sec. 3.5, and SuMa, Behley & Stachniss 2018, Sec. III-C)
// instead of a k-d tree search. Planes are fitted to a pixel's image neighbours on first use.
// Projective pairing needs a start within a few pixels of the truth (a predicted pose); without
// one, scan_alignment.hpp's k-d tree ICP searches from several starts.
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>
#include <riw/lidar_motion/scan_alignment.hpp>
#include <riw/slam/map/range_image.hpp>

#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

namespace riw::lidar_motion {

struct ProjectiveAlignmentConfig {
  int search_half_rows = 1, search_half_cols = 1;  // pixels around the projection searched for the nearest point
  // Pixels whose points fit a plane: 3 x 5 (0.4 x 0.2 deg each) gave kitti-mini 01's online
  // moving-point IoU 68.4 %, as the k-d tree's 8 neighbours did; 5 x 7 and 3 x 7 gave 65.7 %.
  int plane_half_rows = 1, plane_half_cols = 2;
  double plane_radius = 1.0;   // m: a plane's points lie this close to its centre point
  size_t min_plane_points = 6;
  // Across the neighbourhood's main axis its points spread at least this much (RMS, m) and
  // min_spread_ratio times their thickness: one ring's points lie on an arc whose PCA plane is
  // the ring's own (horizontal), not the surface's. (A 2 cm floor dropped near planes: kitti-mini
  // 08's false moving points rose from 398 to 1044.)
  double min_plane_spread = 0.005;
  double min_spread_ratio = 3.0;
  // ICP iterations from a prediction (ScanAlignmentConfig's apply to the k-d tree search from
  // far starts): kitti-mini 01's online IoU 68.4 % at 10, 69.1 % at 6 (stop 20); now the same
  // flags on kitti-mini and the same foggy-jam compare at 3, 4 and 6 (1: 01's false moving
  // points 375 -> 404), and 3.5 cm off KITTI's ground truth at 4 against 3.7 cm at 6.
  int max_iterations = 4;
};

class NeighbourImage {
 public:
  /// An empty image of `geometry`; reset() fills it.
  explicit NeighbourImage(const slam::RangeImageGeometry& geometry, ProjectiveAlignmentConfig config = {});
  /// Every finite point of `scan` (its sensor frame) in a range image of `geometry`.
  NeighbourImage(const PointCloud& scan, const slam::RangeImageGeometry& geometry, ProjectiveAlignmentConfig config = {});
  /// Holds `scan` instead (kept by pointer), reusing the buffers: 3.4 MB allocated per keyframe
  /// cost more in page faults than filling them.
  void reset(const PointCloud& scan);

  const slam::SphericalRangeImage& ranges() const { return ranges_; }
  /// ranges().minFiltered(half_window), made on first use and kept until reset(): the see-through
  /// test reads it once per point of each keyframe that has this scan as a neighbour.
  const slam::SphericalRangeImage& nearestRanges(int half_window) const;
  const PointCloud& scan() const { return *scan_; }
  const ProjectiveAlignmentConfig& config() const { return config_; }
  /// The pixel holding the scan point nearest to q (sensor frame) among the pixels around q's
  /// projection, within sqrt(max_sq_dist); -1 if none.
  int64_t nearestAround(const Eigen::Vector3f& q, float max_sq_dist) const;
  /// The point stored in a pixel that nearestAround returned.
  const Eigen::Vector3f& pointAt(int64_t pixel) const { return vertex_[static_cast<size_t>(pixel)]; }
  /// Unit normal of the plane through a pixel's point and its image neighbours, zero when they
  /// are no plane (thicker than max_thickness RMS, or along one ring). Not thread-safe (cache).
  const Eigen::Vector3f& normal(int64_t pixel, double max_thickness) const;

 private:
  ProjectiveAlignmentConfig config_;
  const PointCloud* scan_ = nullptr;
  slam::SphericalRangeImage ranges_;
  // The nearest return per pixel (NaN = empty), stored in pixel order: the pairing reads a few
  // neighbouring pixels per point, contiguous here, scattered over the scan otherwise.
  std::vector<Eigen::Vector3f> vertex_;
  mutable std::vector<Eigen::Vector3f> normals_;  // per pixel
  mutable std::vector<uint8_t> fitted_;
  mutable std::optional<std::pair<int, slam::SphericalRangeImage>> nearest_;  // half window, image
};

/// Point-to-plane ICP (scan_alignment.hpp's update and gates) of `source` points, given in scan
/// t's frame (usablePoints at the config's source_voxel), against a neighbour image, from `initial` = T_neighbour_t. Returns T_neighbour_t
/// (as ScanAlignment::T_target_source with the neighbour as target). `iterations`, else the
/// target's config, sets the iteration count.
ScanAlignment alignToImage(const std::vector<Eigen::Vector3f>& source, const NeighbourImage& target, const SE3& initial,
                           const ScanAlignmentConfig& config, std::optional<int> iterations = std::nullopt);

}  // namespace riw::lidar_motion
