#pragma once
// The synthetic driving world: a plain-data description of every object (mesh, material,
// semantic class, instance id, pose or time-parametrised trajectory), the ego trajectory and
// the KITTI sensor rig. Built by generateScene() (generator.hpp), rendered by SceneRenderer
// (renderer.hpp). No Embree types here.
//
// Frames: the world frame is z-up (x east, y north), metres. Object meshes are given in their
// own object frame (cars: x forward, y left, z up, origin on the ground under the centre);
// pose(t) = T_world_object. The ego "vehicle" frame is x forward, y left, z up with its origin
// on the ground under the Velodyne.
#include <riw/core/camera.hpp>
#include <riw/core/se3.hpp>
#include <riw/datasets/synth/camera_effects.hpp>

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace riw::synth {

/// SemanticKITTI class ids used by the synthetic world (lower 16 bits of a .label entry).
namespace cls {
constexpr uint16_t kUnlabeled = 0;     // sky / no return
constexpr uint16_t kCar = 10;          // parked (static) car
constexpr uint16_t kRoad = 40;         // road surface
constexpr uint16_t kSidewalk = 48;     // sidewalk / kerb
constexpr uint16_t kBuilding = 50;     // building facade and roof
constexpr uint16_t kFence = 51;        // guard rails, median barrier, low walls, railings
constexpr uint16_t kLaneMarking = 60;  // painted lane marking (SemanticKITTI "lane-marking")
constexpr uint16_t kVegetation = 70;   // tree crowns, hedges, bushes
constexpr uint16_t kTrunk = 71;        // tree trunks
constexpr uint16_t kTerrain = 72;      // grass / ground between roads and buildings
constexpr uint16_t kPole = 80;         // lamp / sign poles, delineators
constexpr uint16_t kTrafficSign = 81;  // sign plates
constexpr uint16_t kOtherObject = 99;  // bins, bollards, hydrants, bike racks
constexpr uint16_t kMovingCar = 252;   // car moving at the frame time
}  // namespace cls

/// Procedural texture applied on top of a material's albedo (evaluated from the hit point in
/// the object frame, so no UVs are needed). All are deterministic functions of position.
enum class Texture : uint8_t {
  kNone = 0,     // flat albedo
  kAsphalt,      // fine grain noise + darker patches
  kConcrete,     // sidewalk slabs: joints every ~0.6 m and speckle
  kBricks,       // running-bond brick pattern with mortar lines
  kFacade,       // bricks/plaster with a grid of dark windows (strong image gradients)
  kBark,         // vertical streaks
  kFoliage,      // high-frequency green noise
  kGlass,        // dark, slightly reflective (car windows)
  kNoise,        // generic multi-octave value noise
  kMarking,      // road paint worn through to the asphalt in places
  kGrass,        // grass with dry patches and bare soil
};

/// Surface appearance for the camera and the LiDAR.
struct Material {
  std::string name;                                // for the scene JSON
  Eigen::Vector3f albedo{0.5f, 0.5f, 0.5f};        // linear RGB reflectance in [0, 1]
  Texture texture = Texture::kNone;                // procedural detail on top of albedo
  float texture_scale = 1.0f;                      // metres per texture period (bricks, slabs)
  float texture_contrast = 0.3f;                   // 0 = albedo only, 1 = full-strength pattern
  float specular = 0.0f;                           // Blinn-Phong specular weight (dry)
  float shininess = 32.0f;                         // Blinn-Phong exponent
  float clearcoat = 0.0f;                          // weight of a mirror-like coat (car paint, glass,
                                                   // lamps): Schlick-Fresnel reflection of the sky /
                                                   // street and a sharp sun glint; 0 = none
  float metallic = 0.0f;                           // 0..1: the Blinn-Phong lobe takes the albedo's
                                                   // colour (metallic paint)
  float lidar_reflectivity = 0.3f;                 // diffuse LiDAR reflectivity in [0, 1]
  bool is_road = false;                            // wets in rain (weather helper / Lighting)
  bool tintable = false;                           // replaced by SceneObject::tint (car paint)
  uint8_t texture_variant = 0;                     // kFacade: style (low nibble: 0 brick,
                                                   // 1 plaster, 2 office glass, 3 concrete
                                                   // panels) | ground floor << 4 (0 as above,
                                                   // 1 shop fronts, 2 doors)
  float lidar_penetration = 0.0f;                  // m: LiDAR returns come from inside a layer
                                                   // this deep (grass blades, leaves), not
                                                   // from its surface (0 = hard surface)
};

/// A triangle mesh in its object frame. triangle_material indexes Scene::materials.
struct Mesh {
  std::string name;                                // e.g. "sedan", "hatchback", "building"
  std::vector<Eigen::Vector3f> vertices;           // object-frame positions (m)
  std::vector<Eigen::Vector3i> triangles;          // counter-clockwise seen from outside
  std::vector<uint16_t> triangle_material;         // one Scene::materials index per triangle
  std::vector<Eigen::Vector3f> normals;            // optional unit shading normal per vertex (object
                                                   // frame; camera only); empty = flat faces
  Eigen::Vector3f half_extent{0, 0, 0};            // half size of the bounding box (cars: box)
  Eigen::Vector3f center{0, 0, 0};                 // bounding-box centre in the object frame
};

/// A pose trajectory sampled at fixed times; at(t) interpolates geodesically (SE3
/// interpolate) and clamps outside [times.front(), times.back()].
struct Trajectory {
  std::vector<double> times;                       // seconds, strictly increasing
  std::vector<SE3> poses;                          // T_world_object at times[i]
  std::vector<double> speeds;                      // m/s at times[i] (for the JSON; may be empty)

  bool empty() const { return poses.empty(); }
  SE3 at(double t) const;
};

/// One object of the world.
struct SceneObject {
  uint16_t instance_id = 0;        // SemanticKITTI instance (upper 16 bits); 0 for stuff
                                   // (road, buildings); every car (parked or moving) has its own
                                   // id, equal to the id in moving_masks_2 for moving cars
  uint16_t semantic_class = 0;     // cls::* (moving cars: kMovingCar, parked: kCar)
  uint32_t mesh = 0;               // index into Scene::meshes (car models are shared)
  Eigen::Vector3f tint{1, 1, 1};   // albedo for materials with tintable = true (paint colour)
  bool moving = false;             // pose from trajectory(t), else from pose
  SE3 pose;                        // T_world_object of a static object
  Trajectory trajectory;           // T_world_object(t) of a moving object
  std::string role;                // "static", "parked", "same-direction", "oncoming",
                                   // "crossing", "lead", "jam" (scene JSON, tests)

  SE3 poseAt(double t) const { return moving ? trajectory.at(t) : pose; }
};

/// The scene's daylight, drawn per scene by sampleDaylight (sky.hpp); Lighting::fromDaylight
/// turns it into the Lighting of the clear-weather render. Colours are linear RGB.
struct SunDefaults {
  double elevation_deg = 50.0;     // sun elevation above the horizon
  double azimuth_deg = 135.0;      // from world +x towards +y
  double turbidity = 3.0;          // haze (Preetham's T)
  double cloud_cover = 0.0;        // share of the cloud layer covered (0 = clear sky)
  uint64_t cloud_seed = 0;         // cloud pattern
  Eigen::Vector3f sun_color{1.00f, 0.97f, 0.90f};   // direct sun (Lighting::sun_color)
  Eigen::Vector3f ambient{0.30f, 0.33f, 0.38f};     // sky + bounce light (Lighting::ambient)
  Eigen::Vector3f sky_zenith{0.25f, 0.45f, 0.85f};  // sky radiance overhead
  Eigen::Vector3f sky_horizon{0.70f, 0.80f, 0.92f}; // sky radiance at the horizon
  double exposure = 1.0;           // metering (Lighting::exposure): brightness kept near the
                                   // reference daylight's
};

/// The complete world of one sequence.
struct Scene {
  std::string scenario;                    // "urban", "highway", "jam"
  uint64_t seed = 0;                       // generator seed
  size_t frames = 0;                       // number of frames
  double frame_rate = 10.0;                // Hz (KITTI: 10)
  std::vector<Material> materials;
  std::vector<Mesh> meshes;
  std::vector<SceneObject> objects;        // static stuff first, then cars
  Trajectory ego;                          // T_world_vehicle(t)
  SE3 T_vehicle_velo;                      // Velodyne on the roof (~1.73 m)
  KittiCalibration calib;                  // KITTI sequence-00 calibration (P0..P3, Tr)
  int image_width = 1241;                  // image_2 size of KITTI 00
  int image_height = 376;
  SunDefaults sun;
  CameraEffects camera_effects;            // image_2's camera (exposure, blur, noise, ...),
                                           // drawn per scene by sampleCameraEffects

  double frameTime(size_t i) const { return static_cast<double>(i) / frame_rate; }
  /// T_world_velo at frame i.
  SE3 veloPose(size_t i) const { return ego.at(frameTime(i)) * T_vehicle_velo; }
  /// T_world_cam(cam) at frame i (cam 0..3; rectified cameras share camera 0's orientation).
  SE3 cameraPose(size_t i, int cam = 0) const;
  /// KITTI ground truth: T_cam0(0)^-1 * T_world_cam0(i) for every frame.
  std::vector<SE3> kittiPoses() const;
};

/// The calibration of KITTI odometry sequence 00 (calib.txt of the odometry benchmark,
/// 2011_10_03 drive family: P0..P3 and Tr, exact numbers).
KittiCalibration kittiSequence00Calibration();

}  // namespace riw::synth
