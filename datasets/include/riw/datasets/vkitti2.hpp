#pragma once
// Virtual KITTI 2 (Cabon et al., 2020) in its released layout, read and written:
//
//   SceneXX/<variation>/frames/rgb/Camera_0/rgb_00000.jpg
//   SceneXX/<variation>/frames/instanceSegmentation/Camera_0/instancegt_00000.png
//   SceneXX/<variation>/{bbox,pose,info,intrinsic,extrinsic}.txt        ("textgt")
//
// instancegt PNGs are 8-bit *indexed* (palette) PNGs whose pixel index is trackID + 1 (0 = no
// object); they are read through libpng because OpenCV expands palettes to colours.
// Text files are space separated with one header line:
//   bbox.txt      frame cameraID trackID left right top bottom number_pixels truncation_ratio
//                 occupancy_ratio isMoving                      (isMoving: True/False, t -> t+1)
//   pose.txt      frame cameraID trackID alpha width height length world_space_X world_space_Y
//                 world_space_Z rotation_world_space_y rotation_world_space_x
//                 rotation_world_space_z camera_space_X camera_space_Y camera_space_Z
//                 rotation_camera_space_y rotation_camera_space_x rotation_camera_space_z
//   info.txt      trackID label model color
//   intrinsic.txt frame cameraID K[0,0] K[1,1] K[0,2] K[1,2]
//   extrinsic.txt frame cameraID r1,1 r1,2 r1,3 t1 r2,1 ... r3,3 t3 0 0 0 1   (world -> camera)
// Rotations are Euler angles composed as R = Ry(ry) * Rx(rx) * Rz(rz).
//
// The VKITTI-moving masks of the RiWNet paper were selected by hand; here an instance is moving
// at frame t when its world pose changes from t to t+1 (t-1 to t at its last frame) by more than
// a small threshold. Readers throw riw::Error naming file:line.
#include <riw/core/camera.hpp>
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>

#include <opencv2/core.hpp>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace riw::vkitti2 {

/// One row of bbox.txt.
struct BBox {
  long line = 0;  // source line (0 when not read from a file)
  int frame = 0, camera = 0, track = 0;
  int left = 0, right = 0, top = 0, bottom = 0;  // inclusive pixel bounds
  long number_pixels = 0;
  double truncation_ratio = 0, occupancy_ratio = 0;
  bool is_moving = false;
};

/// One row of pose.txt: the object's pose in world and camera space.
struct ObjectPose {
  long line = 0;  // source line (0 when not read from a file)
  int frame = 0, camera = 0, track = 0;
  double alpha = 0;
  double width = 0, height = 0, length = 0;
  Eigen::Vector3d world_position = Eigen::Vector3d::Zero();
  Eigen::Vector3d world_rotation = Eigen::Vector3d::Zero();  // (ry, rx, rz) as in the file order
  Eigen::Vector3d camera_position = Eigen::Vector3d::Zero();
  Eigen::Vector3d camera_rotation = Eigen::Vector3d::Zero();  // (ry, rx, rz)

  SE3 worldPose() const;   // T_world_object
  SE3 cameraPose() const;  // T_camera_object
};

/// One row of info.txt.
struct ObjectInfo {
  long line = 0;  // source line (0 when not read from a file)
  int track = 0;
  std::string label = "Car", model = "Sedan4Door", color = "Black";
};

/// One row of intrinsic.txt.
struct Intrinsics {
  long line = 0;  // source line (0 when not read from a file)
  int frame = 0, camera = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

/// One row of extrinsic.txt: T_camera_world.
struct Extrinsics {
  long line = 0;  // source line (0 when not read from a file)
  int frame = 0, camera = 0;
  SE3 T_cam_world;
};

/// R = Ry(ry) * Rx(rx) * Rz(rz), the VKITTI2 convention.
Eigen::Matrix3d rotationFromEuler(double ry, double rx, double rz);
/// Inverse of rotationFromEuler: (ry, rx, rz) with rx in [-pi/2, pi/2].
Eigen::Vector3d eulerFromRotation(const Eigen::Matrix3d& R);

// Text files. Readers check the header and the column count; numbers must be finite.
std::vector<BBox> readBBoxes(const std::string& path);
void writeBBoxes(const std::string& path, const std::vector<BBox>& rows);
std::vector<ObjectPose> readObjectPoses(const std::string& path);
void writeObjectPoses(const std::string& path, const std::vector<ObjectPose>& rows);
std::vector<ObjectInfo> readInfo(const std::string& path);
void writeInfo(const std::string& path, const std::vector<ObjectInfo>& rows);
std::vector<Intrinsics> readIntrinsics(const std::string& path);
void writeIntrinsics(const std::string& path, const std::vector<Intrinsics>& rows);
std::vector<Extrinsics> readExtrinsics(const std::string& path);
void writeExtrinsics(const std::string& path, const std::vector<Extrinsics>& rows);

/// Reads an instancegt PNG: palette index (or grey value) per pixel -> CV_16UC1 (trackID + 1).
cv::Mat readInstancePng(const std::string& path);
/// Writes ids (CV_16UC1 or CV_8UC1, values 0..255) as an 8-bit indexed PNG, atomically.
void writeInstancePng(const std::string& path, const cv::Mat& ids);

/// When an instance counts as moving (per frame).
struct MotionConfig {
  double min_translation_m = 0.03;  // world-position change per frame (0.3 m/s at 10 Hz)
  double min_rotation_rad = 0.01;   // geodesic rotation change per frame
};
/// True when the pose change a -> b exceeds either threshold.
bool poseChanged(const SE3& a, const SE3& b, const MotionConfig& config);

/// Paths of a variation. Empty dirs are resolved by Scene::open.
struct Layout {
  std::string rgb_dir;        // .../frames/rgb/Camera_N
  std::string instance_dir;   // .../frames/instanceSegmentation/Camera_N
  std::string textgt_dir;     // folder holding bbox.txt, pose.txt, ...
};

struct SceneOptions {
  int camera = 0;
  MotionConfig motion;
  /// Override folders (defaults: under the variation dir, or the sibling release folder
  /// vkitti_2.0.3_{textgt,instanceSegmentation}/SceneXX/<variation> of a split download).
  std::string textgt_dir, instance_dir;
};

/// One variation (e.g. Scene01/fog) of Virtual KITTI 2, opened lazily: text ground truth is
/// read at open, images per frame on request.
class Scene {
 public:
  static Scene open(const std::string& variation_dir, const SceneOptions& options = {});

  size_t size() const { return extrinsics_.size(); }
  int camera() const { return options_.camera; }
  const Layout& layout() const { return layout_; }
  std::string rgbPath(size_t frame) const;
  std::string instancePath(size_t frame) const;

  /// Camera-to-world pose and intrinsics of the chosen camera at a frame.
  SE3 T_world_cam(size_t frame) const { return extrinsics_.at(frame).inverse(); }
  const SE3& T_cam_world(size_t frame) const { return extrinsics_.at(frame); }
  PinholeCamera intrinsics(size_t frame) const;

  const std::map<int, ObjectInfo>& info() const { return info_; }
  /// Objects (pose.txt rows of the chosen camera) present in a frame, by trackID.
  const std::map<int, ObjectPose>& objects(size_t frame) const { return poses_.at(frame); }
  const std::map<int, BBox>& boxes(size_t frame) const { return boxes_.at(frame); }

  /// The automatic decision: does track's world pose change at this frame?
  bool isMoving(size_t frame, int track) const;
  /// bbox.txt's isMoving column (nullopt when the track has no box in that frame).
  std::optional<bool> isMovingFlag(size_t frame, int track) const;
  /// Tracks judged moving in a frame (sorted).
  std::vector<int> movingTracks(size_t frame) const;

  cv::Mat loadRgb(size_t frame) const;          // BGR
  cv::Mat loadInstanceIds(size_t frame) const;  // CV_16UC1 trackID + 1
  /// VKITTI-moving masks: instance ids (trackID + 1) of moving tracks only, score 1.
  InstanceMasks loadMovingMasks(size_t frame) const;

 private:
  SceneOptions options_;
  Layout layout_;
  std::vector<SE3> extrinsics_;
  std::vector<Intrinsics> intrinsics_;
  std::vector<std::map<int, ObjectPose>> poses_;
  std::vector<std::map<int, BBox>> boxes_;
  std::map<int, ObjectInfo> info_;
  cv::Size image_size_;
};

/// One object in one frame, as a generator knows it.
struct WriterObject {
  int track = 0;                      // >= 0; its instance id in the id image is track + 1
  SE3 T_world_object;
  double width = 1.8, height = 1.5, length = 4.2;
  std::optional<bool> is_moving;      // default: from the poses, as Scene::isMoving decides
  std::optional<BBox> bbox;           // default: from the id image (bounds, pixel count)
  double truncation_ratio = 0;
};

/// One frame of camera 0.
struct WriterFrame {
  cv::Mat rgb;           // CV_8UC3 BGR
  cv::Mat instance_ids;  // CV_16UC1 or CV_8UC1: track + 1, 0 = background; values <= 255
  SE3 T_cam_world;
  PinholeCamera camera;  // fx, fy, cx, cy
  std::vector<WriterObject> objects;
};

/// Writes one variation in the VKITTI2 layout: images per frame as they come (atomically),
/// text files on finish(). Frames are numbered 0, 1, ... in call order.
class Writer {
 public:
  explicit Writer(std::string variation_dir, MotionConfig motion = {}, int jpeg_quality = 95);
  void addFrame(const WriterFrame& frame);
  /// Writes bbox/pose/info/intrinsic/extrinsic.txt. `info` lists the tracks (missing ones get
  /// a default "Car" row).
  void finish(const std::vector<ObjectInfo>& info = {});
  size_t size() const { return extrinsics_.size(); }

 private:
  std::string dir_;
  MotionConfig motion_;
  int jpeg_quality_;
  std::vector<Extrinsics> extrinsics_;
  std::vector<Intrinsics> intrinsics_;
  std::vector<std::vector<WriterObject>> objects_;
  std::vector<std::map<int, BBox>> image_boxes_;
};

}  // namespace riw::vkitti2
