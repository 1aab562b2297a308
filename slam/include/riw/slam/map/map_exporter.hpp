#pragma once
// `--map-out DIR`: writes the maps of a run, all atomically.
//   DIR/map_cleaned.pcd, DIR/map_cleaned.ply  cleaned point map (world frame, one centroid per
//                                             map voxel)
//   DIR/map_cleaned_full.pcd                  the same cleaning at full resolution: every fused
//                                             scan point whose voxel was kept (what
//                                             DynamicMap_Benchmark's tools score)
//   DIR/map_accumulated.pcd                   the map before the OctoMap step (optional)
//   DIR/octomap.bt                            the octree (OctoMap binary)
//   DIR/removed_points.pcd                    every point the dynamic filter or the map's
//                                             visibility check removed (world)
//   DIR/map_topview.png                       top view, removed points in red
//   DIR/pcd/NNNNNN.pcd                        per-keyframe world-frame scans in the
//                                             DynamicMap_Benchmark layout (binary PCD, fields
//                                             x y z intensity, VIEWPOINT = sensor pose as
//                                             tx ty tz qw qx qy qz, named by frame index)
// World frame: the velodyne frame of the first processed frame. Voxel maps carry a
// "# riwslam voxel_size S" header comment that map-eval reads; the full-resolution map has none.
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>
#include <riw/slam/map/top_view.hpp>

#include <string>
#include <vector>

namespace riw {
class ConfigReader;
}

namespace riw::slam {

class MapFusion;

struct MapExportConfig {
  bool ply = true;
  bool accumulated = true;
  bool octomap = true;
  bool top_view = true;
  bool full_resolution = true;  // map_cleaned_full.pcd (when the fusion kept its points)
  TopViewConfig view;  // section "top_view"

  /// Keys: ply, accumulated, octomap, full_resolution, top_view (section).
  void read(ConfigReader& section);
};

struct MapExportSummary {
  size_t cleaned_points = 0, accumulated_points = 0, removed_points = 0;
  size_t visibility_removed_points = 0;  // of removed_points: seen through by stored scans
  size_t cleaned_full_points = 0;        // map_cleaned_full.pcd
};

/// File names inside the output directory.
struct MapLayout {
  static std::string cleanedPcd(const std::string& dir) { return dir + "/map_cleaned.pcd"; }
  static std::string cleanedPly(const std::string& dir) { return dir + "/map_cleaned.ply"; }
  static std::string cleanedFullPcd(const std::string& dir) { return dir + "/map_cleaned_full.pcd"; }
  static std::string accumulatedPcd(const std::string& dir) { return dir + "/map_accumulated.pcd"; }
  static std::string octomap(const std::string& dir) { return dir + "/octomap.bt"; }
  static std::string removedPcd(const std::string& dir) { return dir + "/removed_points.pcd"; }
  static std::string topView(const std::string& dir) { return dir + "/map_topview.png"; }
  /// DynamicMap_Benchmark: pcd/000042.pcd
  static std::string benchmarkScan(const std::string& dir, size_t frame);
  /// The frame indices of the NNNNNN.pcd scans in a pcd/ folder, sorted (empty when none or no
  /// folder).
  static std::vector<size_t> scanFrames(const std::string& pcd_dir);
};

/// DynamicMap_Benchmark's KITTI scans use the velodyne frame of frame 0 as world (z up; see its
/// semkitti_api.parse_poses): T_velo0_velo_i = Tr^-1 * T_cam0_0_cam0_i * Tr.
SE3 kittiVelodyneWorldPose(const SE3& T_world_cam0, const SE3& T_cam0_velo);

class MapExporter {
 public:
  /// Creates dir (and dir/pcd when scans are written); scans NNNNNN.pcd a previous run left in
  /// dir/pcd are deleted, so the folder holds this run's keyframes only. Throws riw::Error naming
  /// the directory on failure.
  explicit MapExporter(std::string dir, const MapExportConfig& config = {});

  /// Writes dir/pcd/NNNNNN.pcd: the scan (sensor frame) transformed by T_world_sensor, with the
  /// pose in VIEWPOINT. Returns the path.
  std::string writeKeyframeScan(size_t frame, const PointCloud& scan_sensor, const SE3& T_world_sensor) const;
  /// Writes the map files from the fusion state (MapFusion::clean()) and the removed points
  /// (world frame; the visibility check's removed points are added).
  MapExportSummary writeMaps(const MapFusion& fusion, const PointCloud& removed_world) const;

  const std::string& directory() const { return dir_; }

 private:
  std::string dir_;
  MapExportConfig config_;
};

}  // namespace riw::slam
