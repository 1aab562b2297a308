#pragma once
// Writes a synthetic scene as a KITTI odometry tree:
//   DIR/sequences/XX/{velodyne,labels,image_2,image_2_<weather>,moving_masks_2}/NNNNNN.*,
//   DIR/sequences/XX/{calib.txt,times.txt,scene.json}, DIR/poses/XX.txt.
// Every file is written atomically; the loop reports progress with an ETA.
#include <riw/datasets/synth/generator.hpp>
#include <riw/datasets/synth/renderer.hpp>

#include <functional>
#include <string>
#include <vector>

namespace riw::synth {

/// Hooks through which weather variants are produced (implemented by the weather module).
struct WeatherHooks {
  /// Renders the appearance variant `weather` of frame i; `clear` is the clear-weather render
  /// of the same frame (geometry, range, materials). Returns the 8-bit BGR image to write as
  /// image_2_<weather>/NNNNNN.png. Called after `clear` was rendered, renderer at frame time.
  std::function<cv::Mat(const std::string& weather, SceneRenderer& renderer, size_t frame, const CameraFrame& clear)>
      render_variant;
  /// Degrades the LiDAR scan in place for `weather` (fog/rain: attenuation, dropouts, spurious
  /// near returns), keeping every per-point vector (cloud.label, ring, ...) in step; added
  /// spurious points get label 0. Called only with --lidar-weather, with the first of fog/rain.
  std::function<void(const std::string& weather, LidarScan& scan, uint64_t seed)> degrade_lidar;
};

/// What to write.
struct SequenceOptions {
  std::string out_dir;                   // DIR (the KITTI "dataset" root)
  std::string sequence = "00";           // XX
  std::vector<std::string> weather;      // extra variants: fog, rain, sunset, morning, overcast
                                         // ("clear" is image_2 itself and is ignored here)
  bool lidar_weather = false;            // degrade the LiDAR with the first non-clear weather
  bool write_lidar = true;               // velodyne/ + labels/
  bool write_images = true;              // image_2/ + moving_masks_2/
  bool progress = true;                  // Progress line on stderr
  int threads = 0;                       // worker threads (0 = all cores); the output bytes
                                         // do not depend on it (tested)
  CameraRenderOptions camera;            // image_2 render options (its SensorNoise only when
                                         // Scene::camera_effects is disabled; else the scene's
                                         // camera develops every image, see cameraImage)
  LidarConfig lidar;                     // LiDAR options
  Lighting lighting;                     // clear-weather light (sun from Scene::sun if unset)
  bool lighting_from_scene = true;       // use Lighting::fromDaylight(Scene::sun) for image_2
  bool shadows = true;                   // cast shadow rays for image_2
  std::function<bool()> stop_requested;  // polled before each frame (Ctrl-C); may be empty
};

/// The names --weather accepts (besides "clear").
const std::vector<std::string>& knownWeathers();

/// Writes every frame of `scene`. Throws riw::Error for an unwritable directory or an unknown
/// weather without a hook. Returns the number of frames written. times.txt and poses/XX.txt
/// are written last: a run stopped early (stop_requested, or an error while writing a frame)
/// leaves times.txt.partial and poses/XX.txt.partial for the frames it finished instead, so a
/// stopped sequence never looks complete.
size_t writeSequence(const Scene& scene, const SequenceOptions& options, const WeatherHooks& hooks = {});

/// The scene and every object's trajectory as JSON text (written as sequences/XX/scene.json).
std::string sceneJson(const Scene& scene);

/// Per-frame outputs in memory (what writeSequence writes; used by tests and benchmarks).
struct FrameOutputs {
  LidarScan scan;                 // velodyne points + labels
  CameraFrame camera;             // image_2 render (bgr, moving_id, ...)
};
FrameOutputs renderFrame(SceneRenderer& renderer, size_t frame, const SequenceOptions& options);

}  // namespace riw::synth
