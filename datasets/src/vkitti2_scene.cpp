// Virtual KITTI 2 variation reader and the automatic moving-instance decision.
#include <riw/core/error.hpp>
#include <riw/datasets/vkitti2.hpp>

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <filesystem>

#include "vkitti2_paths.hpp"

namespace fs = std::filesystem;

namespace riw::vkitti2 {

namespace {

bool isDir(const std::string& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}
bool isFile(const std::string& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

/// In a split download (vkitti_2.0.3_rgb/SceneXX/var, vkitti_2.0.3_textgt/SceneXX/var, ...) the
/// same variation of another archive: replaces the "_rgb" suffix of the release folder.
std::string siblingRelease(const std::string& variation_dir, const std::string& archive) {
  fs::path out;
  bool replaced = false;
  for (const auto& part : fs::path(variation_dir)) {
    std::string s = part.string();
    if (!replaced && s.rfind("vkitti", 0) == 0 && s.size() > 4 && s.compare(s.size() - 4, 4, "_rgb") == 0) {
      s = s.substr(0, s.size() - 4) + "_" + archive;
      replaced = true;
    }
    out /= s;
  }
  return replaced ? out.string() : std::string();
}

/// Rows of one camera indexed by frame; frames must be 0..n-1, each exactly once.
template <typename Row>
std::vector<Row> perFrame(const std::vector<Row>& rows, int camera, const std::string& path) {
  std::vector<Row> out;
  for (const Row& r : rows) {
    if (r.camera != camera) continue;
    if (static_cast<size_t>(r.frame) != out.size())
      throwFileError(path, r.line, "frame " + std::to_string(r.frame) + " where frame " + std::to_string(out.size()) +
                                       " was expected (camera " + std::to_string(camera) + ")");
    out.push_back(r);
  }
  if (out.empty()) throwFileError(path, 0, "no rows for camera " + std::to_string(camera));
  return out;
}

/// Rows of one camera grouped by frame and track.
template <typename Row>
std::vector<std::map<int, Row>> perFrameTrack(const std::vector<Row>& rows, int camera, size_t frames,
                                              const std::string& path) {
  std::vector<std::map<int, Row>> out(frames);
  for (const Row& r : rows) {
    if (r.camera != camera) continue;
    if (static_cast<size_t>(r.frame) >= frames)
      throwFileError(path, r.line, "frame " + std::to_string(r.frame) + " beyond the " + std::to_string(frames) +
                                       " frames of extrinsic.txt");
    if (!out[r.frame].emplace(r.track, r).second)
      throwFileError(path, r.line, "track " + std::to_string(r.track) + " listed twice in frame " + std::to_string(r.frame));
  }
  return out;
}

}  // namespace

bool poseChanged(const SE3& a, const SE3& b, const MotionConfig& config) {
  const SE3 delta = a.inverse() * b;
  return (b.translation() - a.translation()).norm() > config.min_translation_m ||
         rotationAngle(delta.rotation()) > config.min_rotation_rad;
}

Scene Scene::open(const std::string& variation_dir_in, const SceneOptions& options) {
  std::string dir = variation_dir_in;
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  if (!isDir(dir)) throwFileError(dir, 0, "not a Virtual KITTI 2 variation directory");
  Scene s;
  s.options_ = options;
  const std::string cam = "Camera_" + std::to_string(options.camera);

  s.layout_.rgb_dir = dir + "/frames/rgb/" + cam;
  s.layout_.textgt_dir = options.textgt_dir;
  if (s.layout_.textgt_dir.empty()) {
    s.layout_.textgt_dir = dir;
    const std::string sibling = siblingRelease(dir, "textgt");
    if (!isFile(dir + "/extrinsic.txt") && !sibling.empty() && isFile(sibling + "/extrinsic.txt"))
      s.layout_.textgt_dir = sibling;
  }
  s.layout_.instance_dir = options.instance_dir;
  if (s.layout_.instance_dir.empty()) {
    s.layout_.instance_dir = dir + "/frames/instanceSegmentation/" + cam;
    const std::string sibling = siblingRelease(dir, "instanceSegmentation");
    if (!isDir(s.layout_.instance_dir) && !sibling.empty() && isDir(sibling + "/frames/instanceSegmentation/" + cam))
      s.layout_.instance_dir = sibling + "/frames/instanceSegmentation/" + cam;
  }

  const std::string tg = s.layout_.textgt_dir;
  const std::vector<Extrinsics> ext = perFrame(readExtrinsics(tg + "/extrinsic.txt"), options.camera, tg + "/extrinsic.txt");
  for (const auto& e : ext) s.extrinsics_.push_back(e.T_cam_world);
  const size_t n = s.extrinsics_.size();
  s.intrinsics_ = perFrame(readIntrinsics(tg + "/intrinsic.txt"), options.camera, tg + "/intrinsic.txt");
  if (s.intrinsics_.size() != n)
    throwFileError(tg + "/intrinsic.txt", 0, "has " + std::to_string(s.intrinsics_.size()) + " frames, extrinsic.txt has " +
                                                 std::to_string(n));
  s.poses_ = perFrameTrack(readObjectPoses(tg + "/pose.txt"), options.camera, n, tg + "/pose.txt");
  s.boxes_ = perFrameTrack(readBBoxes(tg + "/bbox.txt"), options.camera, n, tg + "/bbox.txt");
  for (const ObjectInfo& i : readInfo(tg + "/info.txt"))
    if (!s.info_.emplace(i.track, i).second)
      throwFileError(tg + "/info.txt", i.line, "track " + std::to_string(i.track) + " listed twice");

  // When the rgb folder is there it must hold every frame.
  if (isDir(s.layout_.rgb_dir)) {
    for (size_t i = 0; i < n; ++i)
      if (!isFile(s.rgbPath(i))) throwFileError(s.rgbPath(i), 0, "missing frame " + std::to_string(i) + " of " + std::to_string(n));
    if (isFile(s.rgbPath(n))) throwFileError(s.rgbPath(n), 0, "more images than the " + std::to_string(n) + " frames of extrinsic.txt");
    s.image_size_ = s.loadRgb(0).size();
  }
  return s;
}

std::string Scene::rgbPath(size_t frame) const { return indexedPath(layout_.rgb_dir, "rgb_", frame, ".jpg"); }
std::string Scene::instancePath(size_t frame) const { return indexedPath(layout_.instance_dir, "instancegt_", frame, ".png"); }

PinholeCamera Scene::intrinsics(size_t frame) const {
  const Intrinsics& k = intrinsics_.at(frame);
  PinholeCamera c;
  c.fx = k.fx;
  c.fy = k.fy;
  c.cx = k.cx;
  c.cy = k.cy;
  c.width = image_size_.width;
  c.height = image_size_.height;
  return c;
}

bool Scene::isMoving(size_t frame, int track) const {
  if (frame >= size()) return false;
  const auto it = poses_[frame].find(track);
  if (it == poses_[frame].end()) return false;
  const SE3 now = it->second.worldPose();
  // Forward difference, as bbox.txt's isMoving (t -> t+1); backward at a track's last frame.
  if (frame + 1 < size()) {
    const auto next = poses_[frame + 1].find(track);
    if (next != poses_[frame + 1].end()) return poseChanged(now, next->second.worldPose(), options_.motion);
  }
  if (frame > 0) {
    const auto prev = poses_[frame - 1].find(track);
    if (prev != poses_[frame - 1].end()) return poseChanged(prev->second.worldPose(), now, options_.motion);
  }
  return isMovingFlag(frame, track).value_or(false);  // seen in one frame only: trust the file
}

std::optional<bool> Scene::isMovingFlag(size_t frame, int track) const {
  if (frame >= size()) return std::nullopt;
  const auto it = boxes_[frame].find(track);
  if (it == boxes_[frame].end()) return std::nullopt;
  return it->second.is_moving;
}

std::vector<int> Scene::movingTracks(size_t frame) const {
  std::vector<int> out;
  if (frame >= size()) return out;
  for (const auto& [track, pose] : poses_[frame])
    if (isMoving(frame, track)) out.push_back(track);
  return out;
}

cv::Mat Scene::loadRgb(size_t frame) const {
  const std::string p = rgbPath(frame);
  if (!isFile(p)) throwFileError(p, 0, "missing image");
  cv::Mat img = cv::imread(p, cv::IMREAD_COLOR);
  if (img.empty()) throwFileError(p, 0, "cannot decode image");
  return img;
}

cv::Mat Scene::loadInstanceIds(size_t frame) const { return readInstancePng(instancePath(frame)); }

InstanceMasks Scene::loadMovingMasks(size_t frame) const {
  const cv::Mat ids = loadInstanceIds(frame);
  InstanceMasks masks;
  masks.ids = cv::Mat::zeros(ids.size(), CV_16UC1);
  for (int track : movingTracks(frame)) {
    const uint16_t id = static_cast<uint16_t>(track + 1);
    const cv::Mat hit = ids == id;
    if (cv::countNonZero(hit) == 0) continue;
    masks.ids.setTo(id, hit);
    masks.scores[id] = 1.0f;
  }
  return masks;
}

}  // namespace riw::vkitti2
