#pragma once
// Fusion of cleaned keyframe scans into an OctoMap (Hornung et al., Autonomous Robots 2013):
// every scan is reduced to one endpoint per octree leaf, rays from the sensor origin update the
// leaves they cross as free and their endpoints as occupied (log-odds, Eq. 2 of the paper, with
// clamping, Eq. 3), so space that a moving car occupied in one scan is carved free by later
// scans that see through it. Alongside, an accumulated point map (centroids on a finer voxel
// grid) is kept; the cleaned map is the part of it whose octree leaf is occupied at the end, less
// the non-ground points that stored scans saw through (visibility_check.hpp: ray carving only
// frees space that later scans cross, the visibility check works both ways in time).
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>
#include <riw/slam/dynamic/ground.hpp>
#include <riw/slam/map/moving_clusters.hpp>
#include <riw/slam/map/visibility_check.hpp>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace octomap {
class OcTree;
}
namespace riw {
class ConfigReader;
}

namespace riw::slam {

struct MapFusionConfig {
  double resolution = 0.2;      // m, octree leaf size
  double map_voxel = 0.1;       // m, accumulated point map voxel (should divide resolution)
  double max_range = 50.0;      // m; farther points are ignored (no ray, no map point)
  double min_range = 2.5;       // m; closer points (the ego vehicle) are ignored
  double prob_hit = 0.7;        // OctoMap sensor model
  double prob_miss = 0.45;     // (OctoMap's default 0.4 erodes ~1 % of the static points of kitti-mini 07)
  double clamp_min = 0.12;
  double clamp_max = 0.97;
  /// Rays mark space free only up to this distance before their endpoint, so rays that graze a
  /// surface (terrain, walls seen at a shallow angle) do not erode it just before the hit.
  /// > resolution: cast one ray per ray_voxel cell of endpoints (all leaves are still marked
  /// occupied); fewer rays, faster fusion, sparser carving. 0 = one ray per occupied leaf.
  double ray_voxel = 0.0;       // m
  double free_margin = 1.0;     // m (kitti-mini 01: SA after fusion 98.5 % without, 99.3 % with)
  /// Ground points (classified in the sensor frame) are marked occupied without casting their
  /// rays: rays that graze the road would otherwise erode it (the DynamicMap_Benchmark's
  /// "OctoMap w/ ground" variant). Only insert() classifies; insertWorld() takes flags.
  bool ground_without_rays = true;
  GroundConfig ground;          // section "ground"
  /// Range images of the fused scans (and of addVisibilityScan's); cleanedMap() removes the
  /// points they saw through when enabled.
  VisibilityConfig visibility;  // section "visibility"
  /// Moving car-sized clusters between the stored scans (moving_clusters.hpp); their map points
  /// are removed with the visibility step (needs visibility.enabled).
  MovingClusterConfig moving;   // section "moving"
  /// Keep every fused point (world frame, ~20 bytes each) for the full-resolution cleaned map
  /// (MapCleaning::cleaned_full): DynamicMap_Benchmark scores raw points (a ground-truth point is
  /// kept when a map point lies within 0.05 m), which a 0.1 m voxel map fails by storage alone.
  bool full_resolution = true;

  /// Keys as the fields above; "ground", "visibility" and "moving" are sub-sections.
  void read(ConfigReader& section);
};

struct FusionInsertStats {
  size_t input = 0;        // points given
  size_t used = 0;         // finite points within [min_range, max_range]
  size_t rays = 0;         // rays cast (one per occupied non-ground leaf, or per ray_voxel cell)
  size_t ground_leaves = 0;
  double ms = 0;
};

/// The accumulated map split by the cleaning steps (each point in exactly one cloud).
struct MapCleaning {
  PointCloud cleaned;             // kept by OctoMap and by the visibility check
  PointCloud octomap_removed;     // leaf free or unknown at the end
  PointCloud visibility_removed;  // occupied, but seen through by the stored scans or inside moving clusters
  VisibilityStats visibility;
  MovingClusterStats moving;      // removed: by the moving-cluster test (some also seen through)
  /// Every fused point whose map voxel is in `cleaned` (world frame, as fused; empty unless
  /// MapFusionConfig::full_resolution).
  PointCloud cleaned_full;
};

class MapFusion {
 public:
  explicit MapFusion(const MapFusionConfig& config = {});
  ~MapFusion();
  MapFusion(MapFusion&&) noexcept;
  MapFusion& operator=(MapFusion&&) noexcept;

  /// Fuses one cleaned keyframe scan given in the sensor frame (z up) at pose T_world_sensor and
  /// stores the range image of `visibility_scan` (sensor frame, same pose; null = scan_sensor).
  /// Pass the raw scan there: the points the dynamic filter removed are real returns, and holes
  /// where they were would let the background behind a removed car "see through" static points.
  FusionInsertStats insert(const PointCloud& scan_sensor, const SE3& T_world_sensor,
                           const PointCloud* visibility_scan = nullptr);
  /// Fuses points already in the world frame seen from `origin`; `ground` (empty, or one flag
  /// per point) marks points updated as occupied without rays and exempt from the visibility
  /// check. The range image is stored with the world axes as sensor axes.
  FusionInsertStats insertWorld(const PointCloud& scan_world, const Eigen::Vector3d& origin,
                                const std::vector<uint8_t>& ground = {});
  /// Stores only the range image of a scan (sensor frame; raw, as insert's visibility_scan) for
  /// the visibility check: no octree update, no map points (~250 KB and a few ms a scan), for
  /// keyframes between the fused ones. No-op when visibility is disabled. Like insert(), not
  /// thread-safe: call it from the thread that inserts.
  void addVisibilityScan(const PointCloud& scan_sensor, const SE3& T_world_sensor);

  /// Everything inserted, one centroid per map voxel (intensity averaged).
  PointCloud accumulatedMap() const;
  /// Every fused point as inserted (empty unless full_resolution).
  size_t numFullResolutionPoints() const;
  /// The accumulated map split by the cleaning steps (OctoMap, then visibility when enabled).
  MapCleaning clean() const;
  /// clean().cleaned: the accumulated points whose octree leaf is occupied now and, with
  /// visibility.enabled, that no stored scans saw through.
  PointCloud cleanedMap() const;
  /// The accumulated points whose octree leaf is occupied now (OctoMap step only).
  PointCloud octomapCleanedMap() const;
  /// clean().visibility_removed (empty when visibility is disabled).
  PointCloud visibilityRemoved() const;
  /// Occupancy probability of the leaf containing p (nullopt when never observed).
  std::optional<double> occupancy(const Eigen::Vector3d& p) const;
  bool isOccupied(const Eigen::Vector3d& p) const;

  /// Writes the octree as an OctoMap binary (.bt) file, atomically.
  void writeOctree(const std::string& path) const;
  const octomap::OcTree& octree() const;
  /// The stored range images and the see-through test.
  const VisibilityCheck& visibility() const;
  /// The LiDAR moving-cluster step's stored scans (empty unless fusion.moving is enabled).
  const MovingClusters& movingClusters() const;
  size_t numScans() const;
  /// Range images stored for the visibility check (fused scans + addVisibilityScan's).
  size_t numVisibilityScans() const;
  const MapFusionConfig& config() const;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace riw::slam
