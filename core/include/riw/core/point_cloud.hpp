#pragma once
// Point cloud, image and instance-mask types shared by every module.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <cstdint>
#include <map>
#include <vector>

namespace riw {

/// A LiDAR scan in the sensor frame (velodyne: x forward, y left, z up), in ring order.
/// `label` is empty or one SemanticKITTI label per point; `dynamic` is empty or one flag per
/// point marking points on moving objects (from any source: labels, masks, clusters).
struct PointCloud {
  std::vector<Eigen::Vector3f> xyz;
  std::vector<float> intensity;
  std::vector<uint32_t> label;
  std::vector<uint8_t> dynamic;

  size_t size() const { return xyz.size(); }
  bool empty() const { return xyz.empty(); }
  bool hasLabels() const { return !label.empty() && label.size() == xyz.size(); }
  void reserve(size_t n);
  void clear();
  /// Appends point i of other (copies label/dynamic when both clouds carry them).
  void push(const PointCloud& other, size_t i);
  void push(const Eigen::Vector3f& p, float reflectance);
};

/// SemanticKITTI label encoding: class in the lower 16 bits, instance in the upper 16.
inline uint16_t labelClass(uint32_t label) { return static_cast<uint16_t>(label & 0xFFFFu); }
inline uint16_t labelInstance(uint32_t label) { return static_cast<uint16_t>(label >> 16); }
inline uint32_t makeLabel(uint16_t cls, uint16_t instance) {
  return (static_cast<uint32_t>(instance) << 16) | cls;
}
/// Moving classes of SemanticKITTI: 252..259.
inline bool isMovingClass(uint16_t cls) { return cls >= 252 && cls <= 259; }

/// Moving-object instance masks of one image: CV_16UC1 ids (0 = static) and a score per id.
struct InstanceMasks {
  cv::Mat ids;
  std::map<uint16_t, float> scores;
  // Optional per-point moving flags (1 = moving) for the scan the segmenter was given, from a
  // segmenter that sees the LiDAR (lidar-motion): they reach points outside the camera's view.
  std::vector<uint8_t> moving_points;

  /// No instance in the image and no moving point.
  bool empty() const { return (ids.empty() || scores.empty()) && !hasMovingPoints(); }
  bool hasMovingPoints() const;
  /// Binary CV_8UC1 mask (255 where any instance), optionally dilated by `radius` pixels.
  cv::Mat binary(int dilate_radius = 0) const;
};

}  // namespace riw
