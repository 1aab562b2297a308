#pragma once
// Moving points of LiDAR scan t from its neighbour scans, without learning. A car that drove
// away leaves free space that the next scan sees through; a car that approaches stands where the
// previous scan saw farther (Removert's see-through test, Kim & Kim 2020, Sec. III-B, between
// two scans instead of scan-vs-map). Whole car-sized clusters are
// judged, so a few grazing rays do not flag a wall.
#include <riw/core/point_cloud.hpp>
#include <riw/lidar_motion/cluster_shift.hpp>
#include <riw/core/se3.hpp>
#include <riw/slam/dynamic/ground.hpp>
#include <riw/slam/map/range_image.hpp>

#include <cstdint>
#include <vector>

namespace riw::lidar_motion {

struct ScanMotionConfig {
  slam::GroundConfig ground;
  slam::RangeImageGeometry range_image;  // HDL-64E, 0.2 x 0.4 deg
  double max_range = 50.0;               // m; farther points are never flagged
  double see_through_margin = 0.5;       // m: a neighbour's range beyond the point by this ...
  double see_through_relative = 0.03;    // ... or this share of its range, whichever is larger
  int min_filter_half_window = 1;        // pixels: the neighbour's nearest return around the ray
  double cluster_tolerance = 0.5;        // m (voxel connectivity)
  size_t min_cluster_points = 30;
  double min_extent = 1.0, max_extent = 7.5;  // m, footprint diagonal of a car-sized cluster
  // A person: a footprint down to person_min_extent when the cluster stands at least
  // person_min_height tall (low clutter stays out) and at most person_max_height (posts and
  // signs stand taller), with a larger seen-through share. Judged by the see-through test and
  // tracking; the cluster-shift test registers rigid cars only. kitti-mini 05's pedestrian:
  // online IoU 52.7 -> 77.6 %; 01 and 08 unchanged (at a share of 0.3, 01's false moving points
  // 375 -> 448).
  double person_min_extent = 0.4, person_min_height = 1.2, person_max_height = 2.2;
  double person_min_flagged_share = 0.5;  // a person moves whole; thin clutter is grazed in part
  // m. A car 30-40 m away behind a barrier shows its top 0.3-0.8 m: kitti-mini 01 online IoU
  // 69.3 % at 0.5, 77.1 % at 0.4 (05: 40 -> 90 false moving points, no false instance).
  double min_height = 0.4, max_height = 3.5;
  double min_flagged_share = 0.3;        // seen through / (seen through + consistent) in a cluster
  size_t min_flagged_points = 10;
  // A cluster larger than a car is split: its seen-through points clustered at patch_tolerance,
  // each patch's footprint padded by patch_padding, judged as a car of its own.
  double patch_tolerance = 1.0;          // m
  double patch_padding = 0.5;            // m
  // A point is seen through when at least this many neighbours saw through it and they are at
  // least min_vote_share of those that saw it or through it. 1 and 0: any one neighbour (two
  // scans, online); autolabel asks more of a dozen neighbours, as the map's visibility check does.
  size_t min_see_through_votes = 1;
  double min_vote_share = 0.0;
  // The cluster-shift test (cluster_shift.hpp) for car-sized clusters nothing sees through; it
  // needs the neighbours' time offsets and min_agreeing_fits of them, so it is off for the online
  // segmenter's two scans (a creeping car moves a few cm between them, within the poses' noise);
  // autolabel turns it on for its far neighbours.
  bool shift_test = false;
  ClusterShiftConfig shift;
  // Tracking (detectMovingClusters' recently_moving): a car-sized cluster that neither test
  // flags is moving when at least track_overlap of its points lie within track_radius of the
  // points a recent keyframe found moving. A car that creeps, or the last frame of a sequence
  // (no t+1), carries on what the frames before saw.
  double track_radius = 0.5;   // m
  double track_overlap = 0.5;
};

/// One neighbour scan (sensor frame) and the pose of scan t in its frame: q = T_other_t * p.
struct NeighbourScan {
  const PointCloud* scan = nullptr;
  SE3 T_other_t;
  double dt = 0;  // frames from t to the neighbour (t+1: 1, t-3: -3); 0 = unknown (no shift test)
  // The scan's range image (geometry of ScanMotionConfig::range_image) min-filtered over
  // min_filter_half_window, when the caller keeps it (the segmenter's
  // NeighbourImage::nearestRanges serves several keyframes); null: seenThrough builds it.
  const slam::SphericalRangeImage* nearest = nullptr;
  // Its column index for the cluster-shift test when the caller keeps one (the segmenter's kept
  // scans serve several keyframes); null: built here when a cluster first needs it.
  LazyColumnIndex* index = nullptr;
};

struct ScanMotion {
  std::vector<uint8_t> moving;                  // per point of scan t
  std::vector<std::vector<uint32_t>> clusters;  // the moving clusters (point indices)
  std::vector<float> scores;                    // flagged share per moving cluster (0.5 for a shift)
  size_t shifted_clusters = 0;                  // of them, found by the cluster-shift test
  std::vector<uint8_t> tracked;                 // per moving cluster: found by tracking alone
};

/// What a neighbour scan says about a point of scan t, along the ray from its own origin.
enum class Evidence : uint8_t {
  kUnknown = 0,      // outside its image, no return there, or something nearer hides the point
  kConsistent = 1,   // it measured the point's range (within the margin): the point stayed
  kSeenThrough = 2,  // it measured farther: the space where the point was is free now
};

/// The evidence for each point of `candidates`.
std::vector<Evidence> seenThrough(const PointCloud& scan_t, const std::vector<uint32_t>& candidates,
                                 const NeighbourScan& other, const ScanMotionConfig& config);

/// The moving car-sized clusters of scan t from the neighbours' votes (null scans skipped), with
/// config.shift_test the car-sized clusters that shift at one velocity against them, and those
/// that carry on `recently_moving`.
/// `recently_moving`: points (scan t's frame) that a recent keyframe found moving by the tests
/// above, not by tracking; empty: no tracking.
ScanMotion detectMovingClusters(const PointCloud& scan_t, const std::vector<NeighbourScan>& neighbours,
                                const ScanMotionConfig& config, const std::vector<Eigen::Vector3f>& recently_moving = {});

/// Offline tracking: adds to `motion` the movable-sized clusters of scan t without a moving
/// point yet that carry on `moving_nearby` (points in scan t's frame that other frames found
/// moving by their tests, as recently_moving above, but from both time directions). Returns how
/// many clusters it added (marked tracked).
size_t addTrackedClusters(const PointCloud& scan_t, const std::vector<Eigen::Vector3f>& moving_nearby,
                          const ScanMotionConfig& config, ScanMotion& motion);

}  // namespace riw::lidar_motion
