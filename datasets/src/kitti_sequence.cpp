#include <riw/core/error.hpp>
#include <riw/datasets/kitti_io.hpp>
#include <riw/datasets/kitti_sequence.hpp>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cctype>
#include <filesystem>

namespace fs = std::filesystem;

namespace riw {

namespace {

/// Frame indices of the files "NNNNNN<ext>" in dir, sorted; other names are ignored.
std::vector<size_t> listFrameFiles(const std::string& dir, const std::string& ext) {
  std::vector<size_t> indices;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() != 6 + ext.size() || name.compare(6, ext.size(), ext) != 0) continue;
    if (!std::all_of(name.begin(), name.begin() + 6, [](unsigned char c) { return std::isdigit(c); })) continue;
    indices.push_back(static_cast<size_t>(std::stoul(name.substr(0, 6))));
  }
  if (ec) throwFileError(dir, 0, "cannot list directory (" + ec.message() + ")");
  std::sort(indices.begin(), indices.end());
  return indices;
}

/// Checks that `indices` is exactly 0..expected-1; otherwise names the first missing file.
void requireContiguous(const std::vector<size_t>& indices, size_t expected, const std::string& dir,
                       const std::string& ext) {
  for (size_t i = 0; i < expected; ++i) {
    if (i >= indices.size() || indices[i] != i)
      throwFileError(dir + "/" + kitti::frameName(i) + ext, 0,
                     "missing frame " + std::to_string(i) + " of " + std::to_string(expected));
  }
  if (indices.size() > expected)
    throwFileError(dir + "/" + kitti::frameName(indices[expected]) + ext, 0,
                   "unexpected extra frame (the sequence has " + std::to_string(expected) + " frames)");
}

bool isDir(const std::string& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}
bool isFile(const std::string& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

}  // namespace

KittiSequence KittiSequence::open(const std::string& dir_in, const std::string& gt_path, bool load_ground_truth) {
  KittiSequence seq;
  std::string dir = dir_in;
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  if (!isDir(dir)) throwFileError(dir, 0, "not a sequence directory");
  seq.dir_ = dir;
  seq.name_ = fs::path(dir).filename().string();
  seq.calib_ = KittiCalibration::load(dir + "/calib.txt");

  // The frame list comes from velodyne/*.bin, or image_2/*.png for camera-only sequences.
  const std::string velo_dir = dir + "/velodyne", image_dir = dir + "/image_2";
  std::vector<size_t> frames;
  if (isDir(velo_dir)) {
    frames = listFrameFiles(velo_dir, ".bin");
    seq.has_velodyne_ = !frames.empty();
  }
  if (frames.empty() && isDir(image_dir)) frames = listFrameFiles(image_dir, ".png");
  if (frames.empty()) throwFileError(dir, 0, "no frames (neither velodyne/*.bin nor image_2/*.png)");
  const size_t n = frames.back() + 1;
  if (seq.has_velodyne_) requireContiguous(frames, n, velo_dir, ".bin");
  else requireContiguous(frames, n, image_dir, ".png");
  seq.num_frames_ = n;

  // Per-frame folders that exist must hold every frame.
  if (seq.has_velodyne_ && isDir(image_dir)) {
    const auto images = listFrameFiles(image_dir, ".png");
    if (!images.empty()) requireContiguous(images, n, image_dir, ".png");
  }
  if (isDir(dir + "/labels")) {
    const auto labels = listFrameFiles(dir + "/labels", ".label");
    if (!labels.empty()) {
      if (!seq.has_velodyne_) throwFileError(dir + "/labels", 0, "labels without velodyne scans");
      requireContiguous(labels, n, dir + "/labels", ".label");
      seq.has_labels_ = true;
    }
  }

  const std::string times_path = dir + "/times.txt";
  if (isFile(times_path)) {
    seq.times_ = kitti::readTimes(times_path);
    if (seq.times_.size() != n)
      throwFileError(times_path, 0, "has " + std::to_string(seq.times_.size()) + " timestamps for " +
                                        std::to_string(n) + " frames");
  }

  std::string poses = load_ground_truth ? gt_path : "";
  if (poses.empty() && load_ground_truth) {
    const std::string guess = (fs::path(dir).parent_path().parent_path() / "poses" / (seq.name_ + ".txt")).string();
    if (isFile(guess)) poses = guess;
  }
  if (!poses.empty()) {
    seq.gt_ = kitti::readPoses(poses);
    if (seq.gt_.size() != n)
      throwFileError(poses, 0, "has " + std::to_string(seq.gt_.size()) + " poses for " + std::to_string(n) + " frames");
    seq.gt_path_ = poses;
  }

  if (seq.hasImages()) {
    const cv::Mat first = cv::imread(seq.imagePath(0), cv::IMREAD_UNCHANGED);
    if (first.empty()) throwFileError(seq.imagePath(0), 0, "cannot read image");
    seq.image_size_ = first.size();
  }
  return seq;
}

bool KittiSequence::hasImages(const std::string& variant) const { return isFile(imagePath(0, variant)); }

bool KittiSequence::hasMovingMasks() const { return isFile(movingMaskPath(0)); }

std::string KittiSequence::velodynePath(size_t i) const { return dir_ + "/velodyne/" + kitti::frameName(i) + ".bin"; }
std::string KittiSequence::labelPath(size_t i) const { return dir_ + "/labels/" + kitti::frameName(i) + ".label"; }
std::string KittiSequence::imagePath(size_t i, const std::string& variant) const {
  return dir_ + "/" + variant + "/" + kitti::frameName(i) + ".png";
}
std::string KittiSequence::movingMaskPath(size_t i) const {
  return dir_ + "/moving_masks_2/" + kitti::frameName(i) + ".png";
}

namespace {
/// Empty when the folder does not exist; an error when the folder exists but the file is missing
/// or unreadable.
cv::Mat readFrameImage(const std::string& path, int flags) {
  if (!isDir(fs::path(path).parent_path().string())) return {};
  if (!isFile(path)) throwFileError(path, 0, "missing image");
  cv::Mat img = cv::imread(path, flags);
  if (img.empty()) throwFileError(path, 0, "cannot decode image");
  return img;
}
}  // namespace

Frame KittiSequence::load(size_t i, const FrameContent& what) const {
  if (i >= num_frames_)
    throw Error(dir_ + ": frame " + std::to_string(i) + " out of range (sequence has " + std::to_string(num_frames_) +
                " frames)");
  Frame f;
  f.index = i;
  f.timestamp = times_.empty() ? 0.1 * static_cast<double>(i) : times_[i];
  if (what.scan && has_velodyne_) {
    f.scan = kitti::readVelodyne(velodynePath(i));
    if (what.labels && has_labels_) {
      f.scan.label = kitti::readLabels(labelPath(i), f.scan.size());
      if (f.scan.label.size() != f.scan.size())  // readLabels only checks counts > 0
        throwFileError(labelPath(i), 0, "has " + std::to_string(f.scan.label.size()) + " labels for " +
                                            std::to_string(f.scan.size()) + " points");
    }
  }
  if (what.image) f.image = readFrameImage(imagePath(i, what.image_variant), cv::IMREAD_COLOR);
  if (what.moving_mask) {
    cv::Mat m = readFrameImage(movingMaskPath(i), cv::IMREAD_UNCHANGED);
    if (!m.empty()) {
      if (m.channels() != 1) throwFileError(movingMaskPath(i), 0, "moving mask must be single-channel");
      if (m.depth() == CV_8U) m.convertTo(m, CV_16U);
      else if (m.depth() != CV_16U) throwFileError(movingMaskPath(i), 0, "moving mask must be 8- or 16-bit");
    }
    f.moving_mask = m;
  }
  if (!gt_.empty()) f.gt_pose = gt_[i];
  return f;
}

}  // namespace riw
