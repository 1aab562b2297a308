// Writes a Virtual KITTI 2 variation (camera 0) from generic per-frame inputs.
#include <riw/core/atomic_file.hpp>
#include <riw/core/error.hpp>
#include <riw/datasets/vkitti2.hpp>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdio>
#include <set>

#include "vkitti2_paths.hpp"

namespace riw::vkitti2 {

namespace {

double wrapAngle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

/// Tight boxes and pixel counts of every id > 0 in the image.
std::map<int, BBox> boxesFromIds(const cv::Mat& ids16) {
  std::map<int, BBox> boxes;
  for (int y = 0; y < ids16.rows; ++y) {
    const auto* row = ids16.ptr<uint16_t>(y);
    for (int x = 0; x < ids16.cols; ++x) {
      if (!row[x]) continue;
      const int track = row[x] - 1;
      auto [it, fresh] = boxes.try_emplace(track);
      BBox& b = it->second;
      if (fresh) {
        b.track = track;
        b.left = b.right = x;
        b.top = b.bottom = y;
      }
      b.left = std::min(b.left, x);
      b.right = std::max(b.right, x);
      b.top = std::min(b.top, y);
      b.bottom = std::max(b.bottom, y);
      ++b.number_pixels;
    }
  }
  for (auto& [track, b] : boxes)
    b.occupancy_ratio = static_cast<double>(b.number_pixels) / ((b.right - b.left + 1.0) * (b.bottom - b.top + 1.0));
  return boxes;
}

/// The KITTI observation angle: rotation_y relative to the ray to the object, in [-pi, pi].
double observationAngle(double ry_camera, const Eigen::Vector3d& p_camera) {
  return wrapAngle(ry_camera - std::atan2(p_camera.x(), p_camera.z()));
}

}  // namespace

Writer::Writer(std::string variation_dir, MotionConfig motion, int jpeg_quality)
    : dir_(std::move(variation_dir)), motion_(motion), jpeg_quality_(jpeg_quality) {
  ensureDirectory(dir_);
}

void Writer::addFrame(const WriterFrame& f) {
  const size_t index = size();
  const std::string rgb_path = indexedPath(dir_ + "/frames/rgb/Camera_0", "rgb_", index, ".jpg");
  const std::string ids_path = indexedPath(dir_ + "/frames/instanceSegmentation/Camera_0", "instancegt_", index, ".png");
  if (f.rgb.empty() || f.rgb.type() != CV_8UC3) throwFileError(rgb_path, 0, "rgb must be a non-empty CV_8UC3 image");
  if (f.instance_ids.size() != f.rgb.size())
    throwFileError(ids_path, 0, "instance ids must have the rgb image's size");
  if (!(f.camera.fx > 0 && f.camera.fy > 0)) throwFileError(dir_, 0, "camera intrinsics must have positive focal lengths");
  std::set<int> tracks;
  for (const WriterObject& o : f.objects) {
    if (o.track < 0 || o.track > 254) throwFileError(ids_path, 0, "track ids must be in 0..254, got " + std::to_string(o.track));
    if (!tracks.insert(o.track).second) throwFileError(ids_path, 0, "track " + std::to_string(o.track) + " given twice");
  }

  if (f.instance_ids.channels() != 1 || (f.instance_ids.depth() != CV_8U && f.instance_ids.depth() != CV_16U))
    throwFileError(ids_path, 0, "instance ids must be CV_8UC1 or CV_16UC1");
  cv::Mat ids16;
  f.instance_ids.convertTo(ids16, CV_16U);
  double max_id = 0;
  cv::minMaxLoc(ids16, nullptr, &max_id);
  if (max_id > 255) throwFileError(ids_path, 0, "instance id " + std::to_string(int(max_id)) + " does not fit an 8-bit indexed PNG");

  // Validated: now write, so a rejected frame leaves no files behind.
  std::vector<uchar> jpg;
  if (!cv::imencode(".jpg", f.rgb, jpg, {cv::IMWRITE_JPEG_QUALITY, jpeg_quality_}))
    throwFileError(rgb_path, 0, "cannot encode JPEG");
  writeBytesAtomic(rgb_path, jpg.data(), jpg.size());
  writeInstancePng(ids_path, f.instance_ids);

  image_boxes_.push_back(boxesFromIds(ids16));
  Extrinsics e;
  e.frame = static_cast<int>(index);
  e.T_cam_world = f.T_cam_world;
  extrinsics_.push_back(e);
  Intrinsics k;
  k.frame = static_cast<int>(index);
  k.fx = f.camera.fx;
  k.fy = f.camera.fy;
  k.cx = f.camera.cx;
  k.cy = f.camera.cy;
  intrinsics_.push_back(k);
  objects_.push_back(f.objects);
}

void Writer::finish(const std::vector<ObjectInfo>& info) {
  const size_t n = size();
  // Rows exist for the objects that are visible (have pixels) or come with a box, as in the release.
  std::vector<std::map<int, const WriterObject*>> visible(n);
  for (size_t t = 0; t < n; ++t)
    for (const WriterObject& o : objects_[t])
      if (o.bbox || image_boxes_[t].count(o.track)) visible[t][o.track] = &o;

  std::vector<BBox> boxes;
  std::vector<ObjectPose> poses;
  std::set<int> tracks;
  for (size_t t = 0; t < n; ++t) {
    for (const auto& [track, o] : visible[t]) {
      tracks.insert(track);
      // Default isMoving: the reader's rule (forward difference, backward at the last frame).
      bool moving = false;
      if (o->is_moving) {
        moving = *o->is_moving;
      } else if (t + 1 < n && visible[t + 1].count(track)) {
        moving = poseChanged(o->T_world_object, visible[t + 1].at(track)->T_world_object, motion_);
      } else if (t > 0 && visible[t - 1].count(track)) {
        moving = poseChanged(visible[t - 1].at(track)->T_world_object, o->T_world_object, motion_);
      }
      BBox b = o->bbox ? *o->bbox : image_boxes_[t].at(track);
      b.frame = static_cast<int>(t);
      b.camera = 0;
      b.track = track;
      b.truncation_ratio = o->truncation_ratio;
      b.is_moving = moving;
      boxes.push_back(b);

      ObjectPose p;
      p.frame = static_cast<int>(t);
      p.track = track;
      p.width = o->width;
      p.height = o->height;
      p.length = o->length;
      p.world_position = o->T_world_object.translation();
      p.world_rotation = eulerFromRotation(o->T_world_object.rotation());
      const SE3 T_cam_obj = extrinsics_[t].T_cam_world * o->T_world_object;
      p.camera_position = T_cam_obj.translation();
      p.camera_rotation = eulerFromRotation(T_cam_obj.rotation());
      p.alpha = observationAngle(p.camera_rotation[0], p.camera_position);
      poses.push_back(p);
    }
  }

  std::map<int, ObjectInfo> infos;
  for (const ObjectInfo& i : info) infos[i.track] = i;
  for (int track : tracks)
    if (!infos.count(track)) {
      ObjectInfo i;
      i.track = track;
      infos[track] = i;
    }
  std::vector<ObjectInfo> info_rows;
  for (const auto& [track, i] : infos) info_rows.push_back(i);

  writeBBoxes(dir_ + "/bbox.txt", boxes);
  writeObjectPoses(dir_ + "/pose.txt", poses);
  writeInfo(dir_ + "/info.txt", info_rows);
  writeIntrinsics(dir_ + "/intrinsic.txt", intrinsics_);
  writeExtrinsics(dir_ + "/extrinsic.txt", extrinsics_);
  // colors.txt of the release (classSegmentation colours), for tools that expect it.
  writeFileAtomic(dir_ + "/colors.txt", [](std::ostream& out) {
    out << "Category r g b\n"
           "Terrain 210 0 200\nSky 90 200 255\nTree 0 199 0\nVegetation 90 240 0\nBuilding 140 140 140\n"
           "Road 100 60 100\nGuardRail 250 100 255\nTrafficSign 255 255 0\nTrafficLight 200 200 0\n"
           "Pole 255 130 0\nMisc 80 80 80\nTruck 160 60 60\nCar 255 127 80\nVan 0 139 139\nUndefined 0 0 0\n";
  });
}

}  // namespace riw::vkitti2
