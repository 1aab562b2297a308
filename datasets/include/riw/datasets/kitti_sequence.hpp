#pragma once
// A KITTI odometry sequence directory (sequences/XX) opened lazily: frames are listed at open
// and loaded one at a time, so a 4,541-frame sequence is never held in memory.
#include <riw/core/camera.hpp>
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>

#include <optional>
#include <string>
#include <vector>

namespace riw {

/// One frame's data. Images and masks are empty cv::Mats when the files do not exist.
struct Frame {
  size_t index = 0;
  double timestamp = 0;
  PointCloud scan;                  // labels filled when labels/ exists
  cv::Mat image;                    // image_2 (or the chosen variant), BGR
  cv::Mat moving_mask;              // moving_masks_2 (CV_16UC1), when present
  std::optional<SE3> gt_pose;       // T_world_cam0 from poses/XX.txt, when present
};

/// What to load for each frame.
struct FrameContent {
  bool scan = true;
  bool labels = true;
  bool image = false;
  std::string image_variant = "image_2";  // e.g. image_2_fog
  bool moving_mask = false;
};

class KittiSequence {
 public:
  /// dir is ".../sequences/XX". Ground truth is looked up at dir/../../poses/XX.txt, or at
  /// gt_path when given. The frame list is velodyne/NNNNNN.bin (image_2/NNNNNN.png for
  /// camera-only sequences) and must be 0..N-1. Throws riw::Error naming the file when calib.txt
  /// is unusable, a frame is missing from velodyne/, image_2/ or labels/, or times.txt / the
  /// poses do not have N entries. load_ground_truth = false skips the poses (groundTruth() empty).
  static KittiSequence open(const std::string& dir, const std::string& gt_path = "", bool load_ground_truth = true);

  size_t size() const { return num_frames_; }
  const std::string& directory() const { return dir_; }
  const std::string& name() const { return name_; }
  const KittiCalibration& calibration() const { return calib_; }
  const std::vector<double>& times() const { return times_; }
  const std::vector<SE3>& groundTruth() const { return gt_; }  // empty when absent
  bool hasLabels() const { return has_labels_; }
  bool hasVelodyne() const { return has_velodyne_; }
  bool hasImages(const std::string& variant = "image_2") const;
  bool hasMovingMasks() const;
  /// Image size of image_2 (read from the first image; 0x0 when there are none).
  cv::Size imageSize() const { return image_size_; }

  std::string velodynePath(size_t i) const;
  std::string labelPath(size_t i) const;
  std::string imagePath(size_t i, const std::string& variant = "image_2") const;
  std::string movingMaskPath(size_t i) const;

  /// Path of the ground-truth poses in use ("" when there are none).
  const std::string& groundTruthPath() const { return gt_path_; }

  /// Loads frame i (throws riw::Error naming the file on unreadable data). Frame.timestamp is
  /// times.txt's value, or i * 0.1 s (KITTI's nominal 10 Hz) when the sequence has no times.txt.
  /// scan.dynamic stays empty: ground-truth labels never leak into the pipeline's dynamic flags
  /// unless a caller asks for it (e.g. an oracle run marking classes 252..259).
  Frame load(size_t i, const FrameContent& what = {}) const;

 private:
  std::string dir_, name_;
  size_t num_frames_ = 0;
  KittiCalibration calib_;
  std::vector<double> times_;
  std::vector<SE3> gt_;
  bool has_labels_ = false;
  bool has_velodyne_ = false;
  std::string gt_path_;
  cv::Size image_size_;
};

}  // namespace riw
