#pragma once
// LiDAR moving-object test on the stored scans (after the tracking-free variant of scan-to-scan
// object change detection, e.g. Dewan et al., "Motion-based detection and tracking in 3D LiDAR
// scans", ICRA 2016): each stored scan keeps a voxelised copy of its non-ground points in the
// world frame; at clean() time they are clustered (Euclidean, cell connectivity) and car-sized
// clusters are associated between consecutive stored scans. A static object does not move in
// the world, so a cluster whose best same-shape partner in the neighbouring scan is displaced by
// more than min_shift (per axis the smallest of the min-face, max-face and centre shifts, which
// tolerates partial views) while none is in place is moving, unless the neighbouring scan's range
// image measured most of the cluster's points where they were (the object is still there and was
// only clustered differently, or cut differently by an occlusion shadow) or could not see them
// (occluded by something nearer, so the shift proves nothing). Map voxels inside a moving
// cluster's (slightly inflated) box are dynamic unless some stored scan saw them occupied while
// no moving cluster box covered them: this catches platoon cars whose place is refilled by the
// next car, so that no scan ever sees through it.
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace riw {
class ConfigReader;
}

namespace riw::slam {

class VisibilityCheck;

struct MovingClusterConfig {
  /// Needs fusion.visibility. Synthetic jam with oracle masks (compare, estimated poses): DA
  /// 96.6 -> 99.1 % at SA 99.92 %; kitti-mini at ground-truth poses (KittiMiniMaps test): the
  /// same SA with and without the step (99.17 % on 07, 99.13 % on 01).
  bool enabled = true;
  double voxel = 0.2;           // m, voxel of the stored non-ground points
  double max_range = 40.0;      // m; clusters reaching beyond it (cut by the range limit, so they
                                // move with the ego) are not car-sized; points stored to +2 m
  double min_range = 2.5;       // m; closer points (the ego vehicle) are not stored
  double cluster_cell = 0.3;    // m; points in 26-neighbouring cells are connected
  int min_points = 15;          // stored voxels per cluster
  double min_length = 1.0;      // m, longer horizontal extent of a car-sized cluster (partial views) ...
  double max_length = 7.0;
  double max_width = 3.5;       // m, shorter horizontal extent
  double min_height = 0.5;      // m, vertical extent (jam: 1.0 -> DA 97.98 %, 0.5 with min_length 1 -> 99.15 %)
  double max_height = 2.0;
  double max_shape_diff = 1.2;  // m, per sorted extent, for two clusters to match in shape
  double static_shift = 0.5;    // m; a partner within this shift means "in place"
  double min_shift = 1.0;       // m; the best partner shifted more than this means "moved"
  double max_shift = 6.0;       // m, association radius (centroids, horizontal)
  double inflate = 0.3;         // m, box inflation (sides and top)
  double inflate_bottom = 0.1;  // m
  /// Map points lower than this above the map's local ground (map_ground_height.hpp) are never
  /// flagged by the step: the road under a car (used by MapFusion::clean with the strict ground test).
  double min_height_above_ground = 0.15;  // m
  /// A point inside a moving box is kept when at least this many scans saw it while none of
  /// their moving boxes covered it.
  int min_static_seen = 2;  // jam: 1 -> DA 97.64 %, 2 -> 97.98 % (car-sized limits 2-7 x 1-2 m)
  /// Whether cluster a of scan ka left its place by scan kb, from kb's range image at a's points.
  /// More than max_occluded_fraction of them occluded: kb could not see the place, so the shift
  /// proves nothing (a static object behind a passing car). Otherwise, at least
  /// in_place_seen_fraction of the rest measured at their ranges (not seen through, not
  /// missing): a is still there, a static object that kb clustered or an occlusion shadow cut
  /// differently. Either way a is not moving. >= 1 disables a test.
  double max_occluded_fraction = 0.5;
  double in_place_seen_fraction = 0.9;
  int min_seen_points = 3;  // fewer points with a verdict: the tests do not apply

  void read(ConfigReader& section);
};

struct MovingClusterStats {
  size_t scans = 0;
  size_t clusters = 0;         // all clusters of all scans
  size_t car_clusters = 0;     // car-sized
  size_t moving_clusters = 0;
  // Shifted same-shape pairs not moving because the other scan saw the cluster in place / could
  // not see its place:
  size_t seen_in_place = 0;
  size_t hidden = 0;
  size_t candidates = 0;       // map points inside a moving box
  size_t removed = 0;           // flagged (VisibilityStats::removed counts those not seen through too)
  double ms = 0;
};

struct ClusterBox {
  Eigen::Vector3f lo, hi;
  Eigen::Vector3f centroid;
  int points = 0;
  std::vector<Eigen::Vector3f> members;  // the cluster's stored voxel centroids (world frame)
};

class MovingClusters {
 public:
  explicit MovingClusters(const MovingClusterConfig& config = {});

  /// Stores the non-ground points (ground[i] == 0; ground empty = all) of a sensor-frame scan.
  void addScan(const PointCloud& scan_sensor, const SE3& T_world_sensor, const std::vector<uint8_t>& ground);
  /// As addScan for world-frame points seen from origin.
  void addScanWorld(const PointCloud& scan_world, const Eigen::Vector3d& origin, const std::vector<uint8_t>& ground);

  /// Car-sized clusters of stored scan k (world frame).
  std::vector<ClusterBox> carClusters(size_t k, size_t* all_clusters = nullptr) const;
  /// Per stored scan, the boxes of its clusters found moving. With `visibility` (holding the
  /// same scans in the same order) a cluster that the other scan saw in place, or could not see,
  /// is not moving.
  std::vector<std::vector<ClusterBox>> movingBoxes(const VisibilityCheck* visibility = nullptr,
                                                   MovingClusterStats* stats = nullptr) const;

  /// One flag per point (1 = dynamic): inside an inflated moving box of some scan and not seen
  /// (VisibilityCheck::observeScan) by any scan none of whose moving boxes covers it.
  /// `visibility` must hold the same scans in the same order. Points with skip[i] are untested.
  std::vector<uint8_t> dynamicFlags(const std::vector<Eigen::Vector3f>& points, const std::vector<uint8_t>& skip,
                                    const VisibilityCheck& visibility, MovingClusterStats* stats = nullptr) const;

  size_t numScans() const { return scans_.size(); }
  const MovingClusterConfig& config() const { return config_; }

 private:
  /// Stores the non-ground points of a scan: p - sensor_offset is the sensor-frame point, R (.) + t
  /// its world position.
  void store(const PointCloud& scan, const Eigen::Matrix3f& R, const Eigen::Vector3f& t,
             const Eigen::Vector3f& sensor_offset, const std::vector<uint8_t>& ground);

  enum class Departure { kLeft, kStillThere, kHidden };
  Departure departure(const ClusterBox& a, size_t kb, const VisibilityCheck& visibility) const;

  MovingClusterConfig config_;
  std::vector<std::vector<Eigen::Vector3f>> scans_;  // voxel centroids, world frame
  std::vector<Eigen::Vector3f> origins_;             // sensor position per scan
};

}  // namespace riw::slam
