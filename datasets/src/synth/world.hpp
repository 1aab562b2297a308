#pragma once
// Internal: the state shared by the generation steps (layout, dressing, traffic).
#include <riw/datasets/synth/generator.hpp>

#include <unordered_set>
#include <vector>

#include <riw/datasets/synth/car_models.hpp>

#include "mesh_builder.hpp"
#include "random.hpp"
#include "road_path.hpp"
#include "road_surface.hpp"

namespace riw::synth {

/// Street furniture and vegetation materials (addStreetMaterials, street_furniture.cpp).
struct StreetMaterials {
  uint16_t galvanised, dark_metal, hydrant_red, bin_green, bin_grey, sign_face, sign_back, brick_wall, concrete_wall,
      hedge, bush, delineator;
};

/// Indices into Scene::materials.
struct MaterialIds {
  uint16_t asphalt, marking, sidewalk, kerb, terrain, roof, bark, foliage, pole, barrier, rail;
  std::vector<uint16_t> facades;
  CarMaterials car;               // car.paint is the solid paint
  uint16_t car_paint_metallic;    // the metallic paint (car models are built in both)
  StreetMaterials street;
};

/// Sparse 1 m occupancy grid used to keep buildings, trees and poles off roads and each other.
class OccupancyGrid {
 public:
  bool free(const Eigen::Vector2d& p) const { return cells_.count(key(p)) == 0; }
  void mark(const Eigen::Vector2d& p) { cells_.insert(key(p)); }
  /// True when the oriented rectangle (centre, half sizes, yaw) covers only free cells.
  bool rectFree(const Eigen::Vector2d& c, const Eigen::Vector2d& half, double yaw) const;
  void markRect(const Eigen::Vector2d& c, const Eigen::Vector2d& half, double yaw);

 private:
  static int64_t key(const Eigen::Vector2d& p) {
    const int64_t x = static_cast<int64_t>(std::floor(p.x())), y = static_cast<int64_t>(std::floor(p.y()));
    return (x + (1ll << 30)) * (1ll << 31) + (y + (1ll << 30));
  }
  template <typename F>
  static void forRect(const Eigen::Vector2d& c, const Eigen::Vector2d& half, double yaw, F&& f);
  std::unordered_set<int64_t> cells_;
};

/// A position of the ego or a car along a lane over time.
struct LaneMotion {
  int road = 0;            // index into WorldContext::roads
  double lateral = 0;      // lane offset (m, + left of the centre line)
  bool forward = true;     // driving in the direction of increasing s
  std::vector<double> s;   // arc length at WorldContext::times
};

/// A material by its look: albedo, procedural texture (scale, contrast), LiDAR remission and
/// specular share (scene.hpp's Material).
inline Material makeMaterial(const char* name, Eigen::Vector3f albedo, Texture texture, float scale, float contrast,
                             float lidar_reflectivity, float specular = 0.0f) {
  Material m;
  m.name = name;
  m.albedo = albedo;
  m.texture = texture;
  m.texture_scale = scale;
  m.texture_contrast = contrast;
  m.lidar_reflectivity = lidar_reflectivity;
  m.specular = specular;
  return m;
}

struct WorldContext {
  ScenarioConfig config;
  Scene& scene;
  Rng rng;
  MaterialIds mat;
  std::vector<Road> roads;
  RoadSurface surface;               // ground heights (slopes, camber, relief); set before layout
  OccupancyGrid grid;
  std::vector<uint32_t> car_meshes;  // Scene::meshes indices of the car models (traffic.cpp)
  uint16_t next_instance = 1;
  std::vector<double> times;         // common sampling times of all trajectories (s)
  double dt = 0.05;
  size_t t0_index = 0;               // index of t = 0 in times (times start before 0)
  LaneMotion ego;
  int moving_target = 0, parked_target = 0;
  double cruise = 10;

  WorldContext(const ScenarioConfig& c, Scene& s) : config(c), scene(s), rng(c.seed) {}
  uint32_t addMesh(Mesh mesh);
  void addStatic(uint32_t mesh, uint16_t cls, const SE3& pose = SE3(), uint16_t instance = 0,
                 const std::string& role = "static");
  /// Pose of a car at arc length s on a lane, standing on the road surface (height, pitch and
  /// roll from the slope and camber under its wheels).
  SE3 lanePose(int road, double s, double lateral, bool forward) const;
  /// Arc length of a motion at time t (linear interpolation on `times`).
  double sAt(const LaneMotion& m, double t) const;
};

void addMaterials(WorldContext& w);
void addStreetMaterials(WorldContext& w); // street furniture, hedges, more facades
void buildRoads(WorldContext& w);        // road network for the scenario (fills w.roads)
void buildSurface(WorldContext& w);      // the elevation field and cross-section (w.surface)
void buildRoadGeometry(WorldContext& w); // asphalt, markings, kerbs, sidewalks, barriers
void buildTerrain(WorldContext& w);      // grass relief pressed down along the roads
void buildDressing(WorldContext& w);     // buildings, trees, poles, then buildStreetFurniture
/// Kerbside clutter (bins, bollards, signs, hydrants, bike racks), walls, fences, hedges and
/// bushes along the roads; `taken` lists per road and side the arc lengths already used by
/// trees and lamp posts (index 2 * road + (side > 0)).
void buildStreetFurniture(WorldContext& w, const std::vector<std::vector<double>>& taken);
void buildTraffic(WorldContext& w);      // ego, moving and parked cars

}  // namespace riw::synth
