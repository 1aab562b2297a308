#pragma once
// Ray casting of a synth::Scene (Embree 3 behind a pimpl): the HDL-64E-like LiDAR and the
// perspective camera with per-pixel ground truth. The static world is one BVH built once;
// moving cars are Embree instances whose transforms are updated by setTime().
//
// Timing model: every ray of a frame sees the world at the frame time (no rolling shutter
// and no LiDAR motion distortion: the scan is an instantaneous snapshot at the frame time).
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>
#include <riw/datasets/synth/scene.hpp>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <cstdint>
#include <memory>
#include <vector>

namespace riw {
class ConfigReader;
}

namespace riw::synth {

/// Light of one render. The weather variants re-render the same frame with other Lighting.
struct Lighting {
  Eigen::Vector3f sun_direction{0.45f, 0.45f, 0.77f};  // world frame, unit, pointing TO the sun
  Eigen::Vector3f sun_color{1.00f, 0.97f, 0.90f};      // linear RGB irradiance of the sun
  Eigen::Vector3f ambient{0.30f, 0.33f, 0.38f};        // linear RGB sky/ambient irradiance
  Eigen::Vector3f sky_zenith{0.25f, 0.45f, 0.85f};     // linear RGB sky radiance overhead
  Eigen::Vector3f sky_horizon{0.70f, 0.80f, 0.92f};    // linear RGB sky radiance at the horizon
  bool shadows = true;                                 // cast shadow rays towards the sun
  float road_wetness = 0.0f;                           // 0 dry .. 1 wet: is_road materials
                                                       // darken and gain a specular sun glint
  float exposure = 1.0f;                               // multiplies radiance before tone map
  float turbidity = 3.0f;                              // haze (Preetham's T): width of the bright
                                                       // horizon band and of the sun's glow
  float cloud_cover = 0.0f;                            // share of the sky's cloud layer covered
  uint64_t cloud_seed = 0;                             // pattern of the clouds
  // The sky model (gradient, glow, clouds, sun disc) is skyRadiance() in sky.hpp.

  /// Sun from elevation/azimuth (degrees; azimuth from world +x towards +y).
  static Lighting fromSun(double elevation_deg, double azimuth_deg);
  /// A scene's daylight (Scene::sun, drawn by sampleDaylight): sun, sky, ambient, clouds and
  /// metering exposure.
  static Lighting fromDaylight(const SunDefaults& daylight);
};

/// Camera sensor model applied after shading (see toSensorImage).
struct SensorNoise {
  float gaussian_sigma = 2.0f;   // read noise, 8-bit grey levels
  float shot_noise = 0.6f;       // photon noise: sigma = shot_noise * sqrt(value in 8-bit levels)
  float gamma = 2.2f;            // display gamma of the linear -> 8-bit tone curve
};

/// What one camera render computes.
struct CameraRenderOptions {
  int camera = 2;                // KITTI camera index (P0..P3); image_2 = 2
  int width = 0, height = 0;     // 0 -> Scene::image_width/height
  SensorNoise noise;             // sensor noise added to `bgr`
  uint64_t noise_seed = 0;       // per-frame seed (determinism); mixed with the frame index
  bool compute_normals = true;   // fill CameraFrame::normal
  bool make_bgr = true;          // false: leave CameraFrame::bgr empty (the caller develops
                                 // linear_rgb itself, e.g. with camera effects)
};

/// The per-frame camera output. All images are width x height; "no hit" pixels (sky) have
/// range = depth = +inf, semantic = instance = moving_id = 0, material = kNoMaterial.
struct CameraFrame {
  static constexpr uint16_t kNoMaterial = 0xFFFF;
  cv::Mat bgr;            // CV_8UC3, the image_2 PNG: shaded, tone-mapped, with sensor noise
  cv::Mat linear_rgb;     // CV_32FC3 linear RGB radiance before tone mapping and noise
                          // (post-processing input: fog, rain; finish with toSensorImage)
  cv::Mat range;          // CV_32F distance from the camera centre to the hit (m), +inf sky
  cv::Mat depth;          // CV_32F z in the camera frame (m), +inf sky
  cv::Mat semantic;       // CV_16U SemanticKITTI class (cls::*) of the hit
  cv::Mat instance;       // CV_16U instance id of the hit (cars; 0 for stuff)
  cv::Mat moving_id;      // CV_16U instance id where the hit is a moving object, else 0
                          // (this is the moving_masks_2 PNG)
  cv::Mat material;       // CV_16U Scene::materials index of the hit, kNoMaterial for sky
  cv::Mat normal;         // CV_32FC3 world-frame unit normal (x, y, z) of the hit, 0 for sky
  cv::Mat sun_visible;    // CV_8U 255 where the sun lights the hit (not shadowed, facing it)
  Eigen::Vector3f sun_direction;  // the Lighting::sun_direction used (world frame)
  float exposure = 1.0f;          // the Lighting::exposure used (linear_rgb includes it)
  SE3 T_world_cam;        // pose of the rendering camera
  double time = 0;        // scene time of the render (s)
};

/// LiDAR configuration: HDL-64E-like two-block layout.
struct LidarConfig {
  int azimuth_steps = 2083;           // columns per 360 deg turn
  double max_range = 120.0;           // m, no return beyond
  double min_range = 1.0;             // m, returns closer are dropped (own car)
  double range_noise_sigma = 0.015;   // m, Gaussian range noise at zero range ...
  double range_noise_per_m = 0.0002;  // ... growing by this per m of range
  uint64_t noise_seed = 0;            // per-frame seed (mixed with the frame index)
  /// Nominal elevation angles (degrees, beam 0 = top). Empty -> hdl64Elevations().
  std::vector<double> elevations_deg;
  // Per-beam calibration, fixed for the sensor (lidarBeamCalibration): the 64 lasers differ.
  uint64_t calibration_seed = 64;
  double beam_elevation_sigma_deg = 0.04;  // true elevation - nominal (points follow the true one)
  double beam_range_bias_sigma = 0.01;     // m, constant range offset per beam
  double beam_gain_sigma = 0.25;           // log-normal spread of the beams' power x gain
  // Lost returns (lidar_scan.cpp): keep with probability (1 - dropout_rate) * p_detect(P) *
  // (1 - specular_loss * specular^2 * (1 - cos / 2)), P = rho cos(incidence) gain min(1, (10/r)^2),
  // p_detect = 1 / (1 + (detection_threshold / P)^(1 / detection_softness)).
  double dropout_rate = 0.02;              // random loss per return
  double detection_threshold = 4.5e-4;     // P detected half of the time (0 = every hit returns)
  double detection_softness = 0.3;         // width of the detection edge (decades of P)
  double specular_loss = 1.0;              // glossy paint and glass mirror the pulse away
  bool volume_returns = true;              // Material::lidar_penetration: a return comes from
                                           // depth u * penetration (u uniform) below the surface,
                                           // u * penetration / cos(incidence) along the ray
  // Remission (the .bin's 4th float): rho (f + (1 - f) cos) gain exp(-r / range_decay), times
  // (1 + noise N), plus noise / 4 N, clamped to [0, 1] and rounded to the quantum.
  double intensity_incidence_floor = 0.5;  // f: share of the remission that does not fall with incidence
  double intensity_range_decay = 150.0;    // m (0 = no range falloff)
  double intensity_noise = 0.05;
  double intensity_quantum = 0.01;         // KITTI's remissions are multiples of 0.01 (0 = continuous)

  /// The ideal sensor of the earlier releases: nominal beams, 2 cm range noise, every hit
  /// returns, remission = rho (0.2 + 0.8 cos(incidence)).
  static LidarConfig ideal();
  /// Reads a "lidar" section: model (realistic | ideal: the starting point), then any field
  /// by its name (azimuth_steps, max_range, ..., intensity_quantum).
  void read(ConfigReader& section);
};

/// The sensor's own per-beam constants (from LidarConfig's calibration fields).
struct LidarBeamCalibration {
  std::vector<double> elevation_deg;  // true elevation of each beam
  std::vector<double> range_bias_m;   // constant range offset
  std::vector<double> gain;           // power x gain factor (mean ~1)
};
LidarBeamCalibration lidarBeamCalibration(const LidarConfig& config);
/// Returned power (normalised, see LidarConfig) of a return and its detection probability.
double lidarReturnStrength(double reflectivity, double cos_incidence, double gain, double range);
double lidarDetectionProbability(double strength, const LidarConfig& config);
/// The 64 HDL-64E-like elevations: upper block 32 beams +2.0 .. -8.33 deg (1/3 deg), lower
/// block 32 beams -8.83 .. -24.33 deg (1/2 deg), top to bottom.
std::vector<double> hdl64Elevations();

/// One scan in the Velodyne frame, in ring order (beam-major: all returns of beam 0 by
/// azimuth, then beam 1, ...); dropped rays leave no point.
struct LidarScan {
  PointCloud cloud;               // xyz, intensity (reflectance 0..1) and label (class |
                                  // instance << 16) per point
  std::vector<uint16_t> ring;     // beam index per point (0 = top)
  std::vector<uint16_t> column;   // azimuth column per point
  std::vector<float> range;       // measured (noisy) range per point (m)
  std::vector<float> true_range;  // noise-free range per point (m)
  std::vector<float> incidence_cos;  // cos of the incidence angle per point
  std::vector<uint16_t> material; // Scene::materials index per point
};

/// Ray caster of one scene; holds the Embree device, the static BVH and one instance per
/// moving object. Not thread-safe across calls (each call parallelises internally).
class SceneRenderer {
 public:
  /// Builds the BVH; `scene` must outlive the renderer.
  explicit SceneRenderer(const Scene& scene);
  ~SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  const Scene& scene() const;
  /// Places the moving objects at time t (s) and recommits; a no-op when t is unchanged.
  void setTime(double t);
  double time() const;

  /// Renders camera `options.camera` at frame i (calls setTime(frameTime(i))).
  CameraFrame renderCamera(size_t frame, const Lighting& lighting, const CameraRenderOptions& options = {});
  /// Renders from an arbitrary pose and intrinsics at the current time.
  CameraFrame renderCameraAt(const SE3& T_world_cam, const PinholeCamera& camera, const Lighting& lighting,
                             const CameraRenderOptions& options, uint64_t noise_seed);
  /// Scans the LiDAR at frame i (calls setTime(frameTime(i))).
  LidarScan scanLidar(size_t frame, const LidarConfig& config = {});
  /// Scans from an arbitrary Velodyne pose at the current time.
  LidarScan scanLidarAt(const SE3& T_world_velo, const LidarConfig& config, uint64_t noise_seed);

  /// Casts one ray (world frame) at the current time: distance to the first hit or +inf.
  double castRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double max_range = 1e9) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Linear RGB (CV_32FC3) -> 8-bit BGR (CV_8UC3) with the gamma tone curve and deterministic
/// sensor noise (seeded per pixel, so results do not depend on thread scheduling).
cv::Mat toSensorImage(const cv::Mat& linear_rgb, const SensorNoise& noise, uint64_t seed);

}  // namespace riw::synth
