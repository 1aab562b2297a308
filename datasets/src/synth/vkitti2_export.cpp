// A synthetic scene in the Virtual KITTI 2 layout: renders camera frames, maps car instances to
// VKITTI2 track ids and hands everything to vkitti2::Writer (one per variation).
#include <riw/datasets/synth/vkitti2_export.hpp>

#include <riw/core/atomic_file.hpp>
#include <riw/core/error.hpp>
#include <riw/core/progress.hpp>

#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <memory>
#include <optional>

namespace riw::synth {

std::string vkitti2VariationName(const std::string& weather) {
  if (weather == "clear" || weather == "clone") return "clone";
  if (std::find(knownWeathers().begin(), knownWeathers().end(), weather) != knownWeathers().end()) return weather;
  throw Error("unknown weather '" + weather + "' (expected clear, fog, rain, sunset, morning, overcast)");
}

std::string vkitti2SceneName(const std::string& sequence) {
  const bool digits = !sequence.empty() && std::all_of(sequence.begin(), sequence.end(),
                                                       [](unsigned char c) { return std::isdigit(c) != 0; });
  if (digits && sequence.size() < 2) return "Scene0" + sequence;
  return "Scene" + sequence;
}

SE3 kittiObjectFrame() {
  Eigen::Matrix3d R;  // columns: KITTI x, y, z axes in the synth object frame
  R.col(0) = Eigen::Vector3d::UnitX();   // forward
  R.col(1) = -Eigen::Vector3d::UnitZ();  // down
  R.col(2) = Eigen::Vector3d::UnitY();   // x cross y = left
  return SE3(R, Eigen::Vector3d::Zero());
}

Vkitti2TrackMap::Vkitti2TrackMap(const Scene& scene) : scene_(scene) {
  for (size_t i = 0; i < scene.objects.size(); ++i)
    if (scene.objects[i].instance_id != 0) object_of_instance_[scene.objects[i].instance_id] = i;
}

void Vkitti2TrackMap::observe(const cv::Mat& instance) {
  std::array<bool, 65536> seen{};
  for (int y = 0; y < instance.rows; ++y) {
    const auto* row = instance.ptr<uint16_t>(y);
    for (int x = 0; x < instance.cols; ++x) seen[row[x]] = true;
  }
  for (size_t id = 1; id < seen.size(); ++id) {  // ascending: lower instance id first
    if (!seen[id]) continue;
    const auto u = static_cast<uint16_t>(id);
    const auto obj = object_of_instance_.find(u);
    if (obj == object_of_instance_.end() || track_of_instance_.count(u)) continue;
    const int track = static_cast<int>(track_of_instance_.size());
    if (track > 254)
      throw Error("vkitti2 export: more than 255 cars appear in the camera, but VKITTI2 instance PNGs hold 8-bit ids");
    track_of_instance_[u] = track;
    object_of_track_[track] = obj->second;
  }
}

cv::Mat Vkitti2TrackMap::instanceIds(const cv::Mat& instance) const {
  cv::Mat ids = cv::Mat::zeros(instance.size(), CV_16UC1);
  for (int y = 0; y < instance.rows; ++y) {
    const auto* in = instance.ptr<uint16_t>(y);
    auto* out = ids.ptr<uint16_t>(y);
    for (int x = 0; x < instance.cols; ++x) {
      if (!in[x]) continue;
      const auto it = track_of_instance_.find(in[x]);
      if (it != track_of_instance_.end()) out[x] = static_cast<uint16_t>(it->second + 1);
    }
  }
  return ids;
}

int Vkitti2TrackMap::track(size_t object_index) const {
  if (object_index >= scene_.objects.size()) return -1;
  const auto it = track_of_instance_.find(scene_.objects[object_index].instance_id);
  return it == track_of_instance_.end() ? -1 : it->second;
}

PinholeCamera renderIntrinsics(const Scene& s, const CameraRenderOptions& options) {
  // The renderer's rule (camera_render.cpp): scale about pixel centres at a reduced size.
  const int W = s.image_width, H = s.image_height;
  const int w = options.width > 0 ? options.width : W, h = options.height > 0 ? options.height : H;
  PinholeCamera cam = s.calib.camera(options.camera, w, h);
  if (w != W || h != H) {
    const double sx = static_cast<double>(w) / W, sy = static_cast<double>(h) / H;
    cam.fx *= sx;
    cam.cx = (cam.cx + 0.5) * sx - 0.5;
    cam.fy *= sy;
    cam.cy = (cam.cy + 0.5) * sy - 0.5;
  }
  return cam;
}

namespace {

/// isMoving from the scene itself: pose change t -> t+1 (t-1 -> t at the last frame).
bool movesAt(const Scene& scene, const SceneObject& o, size_t frame, const vkitti2::MotionConfig& motion) {
  if (!o.moving) return false;
  if (frame + 1 < scene.frames) return vkitti2::poseChanged(o.poseAt(scene.frameTime(frame)), o.poseAt(scene.frameTime(frame + 1)), motion);
  if (frame > 0) return vkitti2::poseChanged(o.poseAt(scene.frameTime(frame - 1)), o.poseAt(scene.frameTime(frame)), motion);
  return false;
}

std::string colourName(const Eigen::Vector3f& rgb) {
  static const std::array<std::pair<const char*, Eigen::Vector3f>, 8> names = {{
      {"Black", {0.05f, 0.05f, 0.05f}},
      {"White", {0.9f, 0.9f, 0.9f}},
      {"Grey", {0.4f, 0.4f, 0.4f}},
      {"Silver", {0.65f, 0.65f, 0.68f}},
      {"Red", {0.7f, 0.08f, 0.08f}},
      {"Blue", {0.1f, 0.15f, 0.6f}},
      {"Green", {0.1f, 0.45f, 0.15f}},
      {"Yellow", {0.8f, 0.7f, 0.1f}},
  }};
  const auto best = std::min_element(names.begin(), names.end(), [&](const auto& a, const auto& b) {
    return (a.second - rgb).squaredNorm() < (b.second - rgb).squaredNorm();
  });
  return best->first;
}

}  // namespace

double truncationRatio(const Mesh& mesh, const SE3& T_cam_object, const PinholeCamera& camera) {
  // The 2D box of the projected 3D box corners (those in front of the camera) against the image.
  double u0 = 1e300, v0 = 1e300, u1 = -1e300, v1 = -1e300;
  int behind = 0;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3f s((c & 1) ? 1.f : -1.f, (c & 2) ? 1.f : -1.f, (c & 4) ? 1.f : -1.f);
    const Eigen::Vector3d p = T_cam_object * (mesh.center + mesh.half_extent.cwiseProduct(s)).cast<double>();
    const auto uv = camera.project(p, 0.1);
    if (!uv) {
      ++behind;
      continue;
    }
    u0 = std::min(u0, uv->x());
    v0 = std::min(v0, uv->y());
    u1 = std::max(u1, uv->x());
    v1 = std::max(v1, uv->y());
  }
  if (behind == 8) return 1.0;
  const double area = std::max(u1 - u0, 1e-9) * std::max(v1 - v0, 1e-9);
  const double iu = std::max(0.0, std::min(u1, camera.width - 0.5) - std::max(u0, -0.5));
  const double iv = std::max(0.0, std::min(v1, camera.height - 0.5) - std::max(v0, -0.5));
  const double inside = std::min(1.0, iu * iv / area);
  // Corners behind the camera: the box reaches past the image, at least half of it is cut.
  return behind > 0 ? std::max(0.5, 1.0 - inside) : 1.0 - inside;
}

vkitti2::WriterFrame vkitti2Frame(const Scene& scene, size_t frame, const CameraFrame& render, const PinholeCamera& camera,
                                  const Vkitti2TrackMap& tracks, const vkitti2::MotionConfig& motion) {
  vkitti2::WriterFrame f;
  f.rgb = render.bgr;
  f.instance_ids = tracks.instanceIds(render.instance);
  f.T_cam_world = render.T_world_cam.inverse();
  f.camera = camera;
  const SE3 T_obj_kitti = kittiObjectFrame();
  const double t = scene.frameTime(frame);
  for (const auto& [track, index] : tracks.objectOfTrack()) {
    const SceneObject& o = scene.objects[index];
    const Eigen::Vector3f size = scene.meshes[o.mesh].half_extent * 2.0f;  // length, width, height
    vkitti2::WriterObject w;
    w.track = track;
    w.T_world_object = o.poseAt(t) * T_obj_kitti;
    w.length = size.x();
    w.width = size.y();
    w.height = size.z();
    w.is_moving = movesAt(scene, o, frame, motion);
    w.truncation_ratio = truncationRatio(scene.meshes[o.mesh], f.T_cam_world * o.poseAt(t), camera);
    f.objects.push_back(w);
  }
  return f;
}

std::vector<vkitti2::ObjectInfo> vkitti2Info(const Scene& scene, const Vkitti2TrackMap& tracks) {
  std::vector<vkitti2::ObjectInfo> rows;
  for (const auto& [track, index] : tracks.objectOfTrack()) {
    const SceneObject& o = scene.objects[index];
    vkitti2::ObjectInfo i;
    i.track = track;
    i.label = "Car";
    i.model = scene.meshes[o.mesh].name.empty() ? "Sedan4Door" : scene.meshes[o.mesh].name;
    std::replace(i.model.begin(), i.model.end(), ' ', '_');
    i.color = colourName(o.tint);
    rows.push_back(i);
  }
  return rows;
}

size_t writeVkitti2Scene(const Scene& scene, const Vkitti2ExportOptions& options, const WeatherHooks& hooks) {
  if (options.out_dir.empty()) throw Error("vkitti2 export: no output directory");
  std::vector<std::string> weathers = {"clear"}, variations = {"clone"};
  for (const std::string& w : options.render.weather) {
    const std::string v = vkitti2VariationName(w);
    if (std::find(variations.begin(), variations.end(), v) != variations.end()) continue;
    if (!hooks.render_variant) throw Error("weather '" + w + "' needs the weather renderer, which is not available");
    weathers.push_back(w);
    variations.push_back(v);
  }
  const std::string scene_dir = options.out_dir + "/" + options.scene_name;
  ensureDirectory(options.out_dir);
  ensureDirectory(scene_dir);
  std::vector<std::unique_ptr<vkitti2::Writer>> writers;
  for (const std::string& v : variations)
    writers.push_back(std::make_unique<vkitti2::Writer>(scene_dir + "/" + v, options.motion, options.jpeg_quality));

  SequenceOptions render = options.render;
  render.write_lidar = false;
  render.write_images = true;
  std::optional<tbb::global_control> limit;
  if (render.threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(render.threads));
  const PinholeCamera camera = renderIntrinsics(scene, render.camera);
  SceneRenderer renderer(scene);
  Vkitti2TrackMap tracks(scene);
  Progress progress("vkitti2 " + options.scene_name, scene.frames, render.progress);
  for (size_t i = 0; i < scene.frames; ++i) {
    const FrameOutputs out = renderFrame(renderer, i, render);
    tracks.observe(out.camera.instance);
    vkitti2::WriterFrame frame = vkitti2Frame(scene, i, out.camera, camera, tracks, options.motion);
    writers[0]->addFrame(frame);
    for (size_t k = 1; k < weathers.size(); ++k) {
      frame.rgb = hooks.render_variant(weathers[k], renderer, i, out.camera);
      writers[k]->addFrame(frame);
    }
    progress.tick();
  }
  progress.done();
  const std::vector<vkitti2::ObjectInfo> info = vkitti2Info(scene, tracks);
  for (auto& w : writers) w->finish(info);
  return scene.frames;
}

}  // namespace riw::synth
