#pragma once
// Visibility ("seen-through") check of map points against stored scans: Removert's range-image
// comparison (Kim & Kim, "Remove, then Revert", IROS 2020, Eq. 2: a map point is dynamic where a
// scan's range image measures beyond it) and the seen-through test of Pomerleau et al., "Long-term
// 3D map maintenance in dynamic environments", ICRA 2014. A map point p is projected into scan k's
// range image at range r; scan k "saw through" p when the smallest range measured in the pixel
// neighbourhood exceeds r + max(margin, margin_ratio r), and "saw" p when that range is within the
// margin of r (a smaller range is an occlusion and says nothing). p is dynamic when at least
// min_see_through scans saw through it and they are at least min_see_through_fraction of the scans
// that saw through it or saw it. Works in both time directions, unlike ray carving, so a car seen
// only in the last scan is removed when an earlier scan saw through its place.
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>
#include <riw/slam/map/range_image.hpp>

#include <cstdint>
#include <vector>

namespace riw {
class ConfigReader;
}

namespace riw::slam {

struct VisibilityConfig {
  bool enabled = true;
  RangeImageGeometry image;      // keys azimuth_step_deg, elevation_step_deg, elevation_min_deg, elevation_max_deg
  double min_range = 2.5;        // m; closer map points are not tested against a scan (the ego car)
  double max_range = 50.0;       // m; farther map points are not tested against a scan
  int half_window = 1;           // pixels; the measured range is the minimum over (2 h + 1)^2 pixels
  double margin = 0.5;           // m, see-through margin ...
  double margin_ratio = 0.02;    // ... or this fraction of the range, whichever is larger
  int min_see_through = 2;       // scans that must see through a point (kitti-mini at GT, 1 -> 2:
                                 // SA 99.19 -> 99.26 % (07), 99.04 -> 99.21 % (01); jam DA -0.08)
  double min_see_through_fraction = 0.3;  // of the scans that saw it or through it (SA under
                                          // pose error; jam at GT poses: DA -0.05, SA +0.05 points)
  bool test_ground = false;      // ground voxels (grazing rays) are kept untested by default
  // Strict ground test for the exemption (MapFusion::clean): > 0 exempts a ground-classified
  // voxel only when it lies within this height of the map's local ground (map_ground_height.hpp),
  // so wheels and bumpers 0.1-0.3 m above the road, classified ground per scan, are tested too.
  double ground_exempt_height = 0.05; // m; 0 = every ground-classified voxel is exempt
  double ground_cell = 0.5;           // m, xy cell of the map's local ground height
  int ground_window_cells = 2;        // its neighbourhood radius (cells)
  bool ground_plane = true;           // the local ground is a plane fitted to the window's lowest
                                      // points (false: the window's minimum, which sits under a
                                      // sloped road: foggy jam, oracle, SA / DA 99.33 / 99.36 ->
                                      // 99.90 / 99.23 %)
  // Downward propagation (removal_propagation.hpp): voxels up to propagate_max_drop below a
  // removed one (radius propagate_radius_cells columns around it), at most propagate_max_height
  // above the local ground and not strict ground, are removed too. 0 = off.
  double propagate_max_drop = 0.5;    // m; 0 = off
  int propagate_radius_cells = 1;
  double propagate_max_height = 0.45;  // m; kitti-mini 07 at GT: 0.6 -> SA 98.97 %, 0.45 -> 99.19 %
                                       // (static objects under mixed-pixel points), jam DA -0.02

  /// Keys as the fields above (the image geometry inline).
  void read(ConfigReader& section);
};

struct VisibilityStats {
  size_t points = 0;       // given
  size_t tested = 0;       // not skipped
  size_t projections = 0;  // (point, scan) pairs projected
  size_t removed = 0;     // seen through
  size_t propagated = 0;  // removed below those (MapFusion::clean)
  double ms = 0;
};

/// What the stored scans say about one map point.
struct PointVisibility {
  int through = 0;     // measured beyond the point (+ margin)
  int seen = 0;        // measured at the point (within the margin)
  int occluded = 0;    // measured before it
  int no_return = 0;   // projected, but no return in the pixel neighbourhood
  int projected() const { return through + seen + occluded + no_return; }
};

class VisibilityCheck {
 public:
  explicit VisibilityCheck(const VisibilityConfig& config = {});

  /// Stores the range image of a scan given in its sensor frame, seen at T_world_sensor.
  void addScan(const PointCloud& scan_sensor, const SE3& T_world_sensor);
  /// Stores the range image of world-frame points seen from origin (sensor axes = world axes).
  void addScanWorld(const PointCloud& scan_world, const Eigen::Vector3d& origin);

  /// One flag per point (1 = dynamic); points with skip[i] != 0 (skip empty or one per point)
  /// are not tested. Parallel over points.
  std::vector<uint8_t> dynamicFlags(const std::vector<Eigen::Vector3f>& points_world,
                                    const std::vector<uint8_t>& skip, VisibilityStats* stats = nullptr) const;

  /// The scans' verdicts on one world point (scans beyond [min_range, max_range] or whose
  /// elevation span misses it are not counted).
  PointVisibility observe(const Eigen::Vector3f& p_world) const;
  enum class Verdict : uint8_t { kNotCounted, kThrough, kSeen, kOccluded, kNoReturn };
  /// Scan k's verdict on one world point (as counted by observe()).
  Verdict observeScan(size_t k, const Eigen::Vector3f& p_world) const;
  /// The decision rule on a point's verdicts (min_see_through, min_see_through_fraction).
  bool isDynamic(const PointVisibility& v) const;

  size_t numScans() const { return scans_.size(); }
  size_t memoryBytes() const;
  const VisibilityConfig& config() const { return config_; }

 private:
  struct StoredScan {
    Eigen::Matrix3f R_sensor_world;
    Eigen::Vector3f origin;  // sensor position in the world
    SphericalRangeImage image;
  };

  VisibilityConfig config_;
  std::vector<StoredScan> scans_;
};

}  // namespace riw::slam
