#pragma once
// Writes a synthetic scene in the Virtual KITTI 2 layout (vkitti2.hpp) through vkitti2::Writer:
//
//   DIR/SceneXX/clone/...            the clear-weather render (image_2's bytes, as JPEG)
//   DIR/SceneXX/<variation>/...      fog, rain, sunset, morning, overcast on request
//
// What goes where:
//   frames/rgb/Camera_0              the KITTI image_2 render (camera options.render.camera):
//                                    VKITTI2's Camera_0 is the left colour camera
//   frames/instanceSegmentation      every car (parked and moving) as trackID + 1; a car gets
//                                    its trackID when it first appears (0, 1, ... in order of
//                                    first appearance, lower instance id first within a frame)
//   pose.txt                         T_world_object per frame from the scene (trajectory for
//                                    moving cars, the constant pose for parked ones), in the
//                                    KITTI object frame (x forward, y down, z left; origin on
//                                    the ground under the box centre) so rotation_camera_space_y
//                                    is KITTI's rotation_y; the world frame is the scene's (z up)
//   extrinsic.txt / intrinsic.txt    T_cam_world and fx, fy, cx, cy of the render (scaled at a
//                                    reduced image size exactly as the renderer does)
//   bbox.txt                         tight boxes and pixel counts from the id image,
//                                    truncation_ratio from the projected 3D box; isMoving
//                                    from the scene's own trajectories (pose change t -> t+1
//                                    under vkitti2::MotionConfig, t-1 -> t at the last frame)
// The variations share all ground truth; only rgb differs (rendered by WeatherHooks).
#include <riw/datasets/synth/sequence_writer.hpp>
#include <riw/datasets/vkitti2.hpp>

#include <map>
#include <string>
#include <vector>

namespace riw::synth {

/// What to export.
struct Vkitti2ExportOptions {
  std::string out_dir;                // DIR
  std::string scene_name = "Scene01"; // SceneXX
  /// Camera, light, weather list, threads and progress of the render (as for writeSequence;
  /// out_dir, lidar and write_* are ignored). "clear" -> clone is always written.
  SequenceOptions render;
  vkitti2::MotionConfig motion;       // the isMoving rule (the reader's default)
  int jpeg_quality = 95;
};

/// VKITTI2 variation name of one of our weathers: clear -> clone, fog, rain, sunset, morning,
/// overcast keep their names. Throws riw::Error for other names.
std::string vkitti2VariationName(const std::string& weather);

/// "SceneXX" for a KITTI sequence name: digits are zero-padded to two ("3" -> "Scene03"),
/// anything else is appended as it is.
std::string vkitti2SceneName(const std::string& sequence);

/// T_object_kitti: the KITTI/VKITTI2 object frame (x forward, y down, z = x cross y) in a synth
/// object frame (x forward, y left, z up); both have their origin on the ground.
SE3 kittiObjectFrame();

/// Assigns VKITTI2 track ids to the scene's cars in order of first appearance.
class Vkitti2TrackMap {
 public:
  explicit Vkitti2TrackMap(const Scene& scene);
  /// Gives every car instance seen in `instance` (CameraFrame::instance) a track id; throws
  /// riw::Error when more than 255 cars appear (8-bit instance PNGs).
  void observe(const cv::Mat& instance);
  /// CameraFrame::instance -> trackID + 1 (CV_16UC1, 0 = background / unknown).
  cv::Mat instanceIds(const cv::Mat& instance) const;
  /// Track of a scene object index (-1: not seen yet or not a car).
  int track(size_t object_index) const;
  const std::map<int, size_t>& objectOfTrack() const { return object_of_track_; }

 private:
  const Scene& scene_;
  std::map<uint16_t, size_t> object_of_instance_;  // car instance id -> scene object index
  std::map<uint16_t, int> track_of_instance_;
  std::map<int, size_t> object_of_track_;
};

/// The Writer input of one frame: ids via `tracks` (already observed), camera from the render,
/// every tracked car with its pose at the frame time and the scene's isMoving.
vkitti2::WriterFrame vkitti2Frame(const Scene& scene, size_t frame, const CameraFrame& render,
                                  const PinholeCamera& camera, const Vkitti2TrackMap& tracks,
                                  const vkitti2::MotionConfig& motion);

/// Intrinsics of a camera render (CameraRenderOptions: camera index, reduced size scaling).
PinholeCamera renderIntrinsics(const Scene& scene, const CameraRenderOptions& options);

/// Fraction of a car's projected 3D box (mesh bounds) outside the image, in [0, 1] (at least
/// 0.5 when part of the box is behind the camera; 1 when all of it is).
double truncationRatio(const Mesh& mesh, const SE3& T_cam_object, const PinholeCamera& camera);

/// info.txt rows: label "Car", model from the mesh name, colour from the tint.
std::vector<vkitti2::ObjectInfo> vkitti2Info(const Scene& scene, const Vkitti2TrackMap& tracks);

/// Writes every frame of `scene` as DIR/SceneXX/{clone,<variation>...}. Throws riw::Error for an
/// unwritable directory or an unknown weather / one without a hook. Returns the frame count.
size_t writeVkitti2Scene(const Scene& scene, const Vkitti2ExportOptions& options, const WeatherHooks& hooks = {});

}  // namespace riw::synth
