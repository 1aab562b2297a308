#include <riw/datasets/synth/sequence_writer.hpp>

#include <riw/core/atomic_file.hpp>
#include <riw/core/error.hpp>
#include <riw/core/progress.hpp>
#include <riw/datasets/kitti_io.hpp>

#include <nlohmann/json.hpp>

#include "random.hpp"

#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>

namespace riw::synth {

const std::vector<std::string>& knownWeathers() {
  static const std::vector<std::string> names = {"fog", "rain", "sunset", "morning", "overcast"};
  return names;
}

namespace {

nlohmann::json poseJson(const SE3& p) {
  const Eigen::Vector3d t = p.translation();
  const Eigen::Vector3d x = p.rotation().col(0);
  return {t.x(), t.y(), t.z(), std::atan2(x.y(), x.x())};
}

nlohmann::json trajectoryJson(const Scene& s, const Trajectory& tr) {
  nlohmann::json a = nlohmann::json::array();
  for (size_t i = 0; i < s.frames; ++i) {
    const double t = s.frameTime(i);
    nlohmann::json e = poseJson(tr.at(t));
    e.insert(e.begin(), t);
    if (!tr.speeds.empty()) {
      const size_t k = static_cast<size_t>(std::upper_bound(tr.times.begin(), tr.times.end(), t + 1e-9) - tr.times.begin());
      e.push_back(tr.speeds[k == 0 ? 0 : k - 1]);
    }
    a.push_back(e);
  }
  return a;
}

}  // namespace

std::string sceneJson(const Scene& s) {
  nlohmann::json j;
  j["format"] = "riwslam-synth-scene-1";
  j["scenario"] = s.scenario;
  j["seed"] = s.seed;
  j["frames"] = s.frames;
  j["frame_rate"] = s.frame_rate;
  j["image_size"] = {s.image_width, s.image_height};
  const auto rgb = [](const Eigen::Vector3f& c) { return nlohmann::json::array({c.x(), c.y(), c.z()}); };
  j["sun"] = {{"elevation_deg", s.sun.elevation_deg}, {"azimuth_deg", s.sun.azimuth_deg},
              {"turbidity", s.sun.turbidity},         {"cloud_cover", s.sun.cloud_cover},
              {"sun_colour", rgb(s.sun.sun_color)},   {"ambient", rgb(s.sun.ambient)},
              {"sky_zenith", rgb(s.sun.sky_zenith)},  {"sky_horizon", rgb(s.sun.sky_horizon)},
              {"exposure", s.sun.exposure}};
  const CameraEffects& fx = s.camera_effects;
  j["camera_effects"] = {{"enabled", fx.enabled},
                         {"exposure", fx.exposure},
                         {"white_balance", rgb(fx.white_balance)},
                         {"vignetting_corner", fx.vignetting_corner},
                         {"blur_sigma", fx.blur_sigma},
                         {"shake_max", fx.shake_max},
                         {"shot_noise", fx.shot_noise},
                         {"read_noise", fx.read_noise},
                         {"saturation", fx.saturation},
                         {"gamma", fx.gamma},
                         {"contrast", fx.contrast},
                         {"chroma_blur_sigma", fx.chroma_blur_sigma},
                         {"exposure_drift_ev", fx.exposure_drift_ev}};
  j["T_vehicle_velo"] = s.T_vehicle_velo.toKitti();
  j["trajectory_columns"] = {"t", "x", "y", "z", "yaw", "speed"};
  j["pose_columns"] = {"x", "y", "z", "yaw"};
  j["ego"] = trajectoryJson(s, s.ego);
  nlohmann::json mats = nlohmann::json::array();
  for (const Material& m : s.materials)
    mats.push_back({{"name", m.name}, {"albedo", {m.albedo.x(), m.albedo.y(), m.albedo.z()}},
                    {"lidar_reflectivity", m.lidar_reflectivity}, {"is_road", m.is_road}});
  j["materials"] = mats;
  nlohmann::json objs = nlohmann::json::array();
  for (const SceneObject& o : s.objects) {
    const Mesh& mesh = s.meshes[o.mesh];
    nlohmann::json e = {{"instance_id", o.instance_id},
                        {"class", o.semantic_class},
                        {"role", o.role},
                        {"mesh", mesh.name},
                        {"triangles", mesh.triangles.size()},
                        {"half_extent", {mesh.half_extent.x(), mesh.half_extent.y(), mesh.half_extent.z()}},
                        {"moving", o.moving}};
    if (o.instance_id != 0) e["colour"] = {o.tint.x(), o.tint.y(), o.tint.z()};
    if (o.moving)
      e["trajectory"] = trajectoryJson(s, o.trajectory);
    else
      e["pose"] = poseJson(o.pose);
    objs.push_back(e);
  }
  j["objects"] = objs;
  return j.dump(1);
}

FrameOutputs renderFrame(SceneRenderer& renderer, size_t frame, const SequenceOptions& options) {
  FrameOutputs out;
  const Scene& s = renderer.scene();
  if (options.write_lidar) out.scan = renderer.scanLidar(frame, options.lidar);
  if (options.write_images) {
    Lighting light = options.lighting_from_scene ? Lighting::fromDaylight(s.sun) : options.lighting;
    light.shadows = light.shadows && options.shadows;
    CameraRenderOptions camera = options.camera;
    camera.make_bgr = !s.camera_effects.enabled;  // else developed below
    out.camera = renderer.renderCamera(frame, light, camera);
    if (s.camera_effects.enabled)  // the camera, last stage of the image (weather: synth_weather.cpp)
      out.camera.bgr = cameraImage(out.camera.linear_rgb, s.camera_effects, frame,
                                   hash3(options.camera.noise_seed, 0xCA3E7Aull, frame), options.camera.noise);
  }
  return out;
}

namespace {
/// Renders frame i and writes its scan, labels, image, mask and weather variants.
void writeFrame(SceneRenderer& renderer, size_t i, const SequenceOptions& options, const WeatherHooks& hooks,
                const std::string& lidar_weather, const std::vector<std::string>& variants, const std::string& seq) {
  FrameOutputs f = renderFrame(renderer, i, options);
  const Scene& scene = renderer.scene();
  const std::string name = kitti::frameName(i);
  if (options.write_lidar) {
    if (!lidar_weather.empty()) hooks.degrade_lidar(lidar_weather, f.scan, hash3(scene.seed, 0xFA11ull, i));
    kitti::writeVelodyne(seq + "/velodyne/" + name + ".bin", f.scan.cloud);
    kitti::writeLabels(seq + "/labels/" + name + ".label", f.scan.cloud.label);
  }
  if (options.write_images) {
    writeImageAtomic(seq + "/image_2/" + name + ".png", f.camera.bgr);
    writeImageAtomic(seq + "/moving_masks_2/" + name + ".png", f.camera.moving_id);
    for (const std::string& w : variants) {
      const cv::Mat img = hooks.render_variant(w, renderer, i, f.camera);
      writeImageAtomic(seq + "/image_2_" + w + "/" + name + ".png", img);
    }
  }
}
}  // namespace

size_t writeSequence(const Scene& scene, const SequenceOptions& options, const WeatherHooks& hooks) {
  std::vector<std::string> variants;
  for (const std::string& w : options.weather) {
    if (w == "clear") continue;
    if (std::find(knownWeathers().begin(), knownWeathers().end(), w) == knownWeathers().end())
      throw Error("unknown weather '" + w + "' (expected clear, fog, rain, sunset, morning, overcast)");
    if (!hooks.render_variant) throw Error("weather '" + w + "' needs the weather renderer, which is not available");
    if (std::find(variants.begin(), variants.end(), w) == variants.end()) variants.push_back(w);
  }
  std::string lidar_weather;
  if (options.lidar_weather) {
    for (const std::string& w : variants)
      if (w == "fog" || w == "rain") {
        lidar_weather = w;
        break;
      }
    if (lidar_weather.empty()) throw Error("--lidar-weather needs fog or rain among the weathers");
    if (!hooks.degrade_lidar) throw Error("--lidar-weather needs the weather module, which is not available");
  }
  if (options.out_dir.empty()) throw Error("synth: no output directory");
  const std::string seq = options.out_dir + "/sequences/" + options.sequence;
  ensureDirectory(options.out_dir);
  ensureDirectory(seq);
  ensureDirectory(options.out_dir + "/poses");
  if (options.write_lidar) {
    ensureDirectory(seq + "/velodyne");
    ensureDirectory(seq + "/labels");
  }
  if (options.write_images) {
    ensureDirectory(seq + "/image_2");
    ensureDirectory(seq + "/moving_masks_2");
    for (const std::string& w : variants) ensureDirectory(seq + "/image_2_" + w);
  }
  scene.calib.save(seq + "/calib.txt");
  const std::string times_path = seq + "/times.txt";
  const std::string poses_path = options.out_dir + "/poses/" + options.sequence + ".txt";
  // The first `frames` entries of times and poses, complete or as .partial.
  auto writeTimesAndPoses = [&](size_t frames, const std::string& suffix) {
    std::vector<double> times;
    for (size_t i = 0; i < frames; ++i) times.push_back(scene.frameTime(i));
    std::vector<SE3> poses = scene.kittiPoses();
    poses.resize(frames);
    kitti::writeTimes(times_path + suffix, times);
    kitti::writePoses(poses_path + suffix, poses);
  };
  std::error_code ec;  // an earlier run's files are out of date
  for (const std::string& p : {times_path, poses_path, times_path + ".partial", poses_path + ".partial"})
    std::filesystem::remove(p, ec);
  const std::string json = sceneJson(scene);
  writeBytesAtomic(seq + "/scene.json", json.data(), json.size());

  std::optional<tbb::global_control> limit;
  if (options.threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(options.threads));
  SceneRenderer renderer(scene);
  Progress progress("synth " + options.sequence, scene.frames, options.progress);
  size_t done = 0;
  auto stopEarly = [&] {
    progress.done();
    writeTimesAndPoses(done, ".partial");
    return done;
  };
  for (size_t i = 0; i < scene.frames; ++i, done = i) {
    if (options.stop_requested && options.stop_requested()) return stopEarly();
    try {
      writeFrame(renderer, i, options, hooks, lidar_weather, variants, seq);
    } catch (...) {
      stopEarly();
      throw;
    }
    progress.tick();
  }
  progress.done();
  writeTimesAndPoses(scene.frames, "");
  return scene.frames;
}

}  // namespace riw::synth
