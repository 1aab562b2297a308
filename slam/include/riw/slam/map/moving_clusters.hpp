#pragma once
// LiDAR moving-object test on the stored scans (after the tracking-free variant of scan-to-scan
// object change detection, e.g. Dewan et al., "Motion-based detection and tracking in 3D LiDAR
// scans", ICRA 2016): each stored scan keeps a voxelised copy of its non-ground points in the
// world frame; at clean() time they are clustered (Euclidean, cell connectivity) and car-sized
// clusters are associated between consecutive stored scans. A static object does not move in
// the world, so a cluster whose best same-shape partner in the neighbouring scan is displaced by
// more than min_shift (per axis the smallest of the min-face, max-face and centre shifts, which
// tolerates partial views) while none is in place is moving. Map voxels inside a moving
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
  /// Off by default: on the synthetic jam (oracle masks, fog) it lifts DA 96.89 -> 99.15 % at SA
  /// 99.86 % (urban static SA 99.86 -> 99.85 %), but on kitti-mini 07 / 01 the map SA drops to
  /// 98.3 / 97.3 %: occlusion shadows cut static walls into car-sized pieces that move with the ego.
  bool enabled = false;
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
  /// A point inside a moving box is kept when at least this many scans saw it while none of
  /// their moving boxes covered it.
  int min_static_seen = 2;  // jam: 1 -> DA 97.64 %, 2 -> 97.98 % (car-sized limits 2-7 x 1-2 m)

  void read(ConfigReader& section);
};

struct MovingClusterStats {
  size_t scans = 0;
  size_t clusters = 0;         // all clusters of all scans
  size_t car_clusters = 0;     // car-sized
  size_t moving_clusters = 0;
  size_t candidates = 0;       // map points inside a moving box
  size_t removed = 0;           // flagged (VisibilityStats::removed counts those not seen through too)
  double ms = 0;
};

struct ClusterBox {
  Eigen::Vector3f lo, hi;
  Eigen::Vector3f centroid;
  int points = 0;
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
  /// Per stored scan, the boxes of its clusters found moving.
  std::vector<std::vector<ClusterBox>> movingBoxes(MovingClusterStats* stats = nullptr) const;

  /// One flag per point (1 = dynamic): inside an inflated moving box of some scan and not seen
  /// (VisibilityCheck::observeScan) by any scan none of whose moving boxes covers it.
  /// `visibility` must hold the same scans in the same order. Points with skip[i] are untested.
  std::vector<uint8_t> dynamicFlags(const std::vector<Eigen::Vector3f>& points, const std::vector<uint8_t>& skip,
                                    const VisibilityCheck& visibility, MovingClusterStats* stats = nullptr) const;

  size_t numScans() const { return scans_.size(); }
  const MovingClusterConfig& config() const { return config_; }

 private:
  MovingClusterConfig config_;
  std::vector<std::vector<Eigen::Vector3f>> scans_;  // voxel centroids, world frame
  std::vector<Eigen::Vector3f> origins_;             // sensor position per scan
};

}  // namespace riw::slam
