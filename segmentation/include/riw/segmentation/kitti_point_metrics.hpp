#pragma once
// Scoring moving-object masks on real KITTI frames against SemanticKITTI point labels, which
// give no masks: the labelled scan points are projected into the image (P_i * Tr) and a mask is
// judged by the labelled points that fall inside it. Moving = isMovingClass (252..259); an
// instance is one (class, instance id) pair, i.e. one full moving label. Points carry no
// visibility test (LiDAR and camera see slightly different sides), so a point hidden from the
// camera behind a car counts where it projects.
#include <riw/core/camera.hpp>
#include <riw/core/point_cloud.hpp>

#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace riw {

/// A labelled LiDAR point projected into the image.
struct ProjectedLabel {
  cv::Point pixel;
  bool moving = false;
  uint32_t instance = 0;  // the full SemanticKITTI label of a moving point (class + instance), 0 when static
};

/// Projects every labelled point of `scan` (classes 0 "unlabeled" and 1 "outlier" carry no
/// ground truth and are skipped) into image `camera` of `calib`: points in front of the camera
/// whose rounded pixel lies inside an image of `size`. Empty when the scan has no labels.
std::vector<ProjectedLabel> projectLabels(const PointCloud& scan, const KittiCalibration& calib, cv::Size size,
                                          int camera = 2);

struct PointMetricConfig {
  size_t min_instance_points = 20;  // a moving instance with fewer projected points is not scored
  double found_fraction = 0.5;      // found when this share of its points is inside one mask
  size_t min_false_points = 20;     // a mask with this many static points and no moving one is false
};

/// Counts of one frame or, added up, of many (micro averages over frames).
struct PointMetricCounts {
  size_t frames = 0;
  size_t labelled_in_masks = 0;  // labelled points inside any predicted mask
  size_t moving_in_masks = 0;    // moving points inside any predicted mask
  size_t moving_points = 0;      // moving points in the image
  size_t instances = 0;          // moving instances with >= min_instance_points points
  size_t instances_found = 0;    // of those, >= found_fraction of the points inside one mask
  size_t false_instances = 0;    // masks with >= min_false_points static points and no moving one

  PointMetricCounts& operator+=(const PointMetricCounts& other);

  // Fractions in [0, 1]. As InstanceMetrics: an undefined ratio is 0, except that with nothing
  // predicted (no labelled point in a mask) and nothing true (no moving point) precision and
  // recall are 1, and with no predicted mask point and no scored instance instance recall is 1.
  double pointPrecision() const;  // moving_in_masks / labelled_in_masks
  double pointRecall() const;     // moving_in_masks / moving_points
  double instanceRecall() const;  // instances_found / instances
  double falseInstancesPerFrame() const;  // false_instances / frames (0 without frames)
};

/// Scores one frame: `predicted` is the segmenter's CV_16UC1 id image (0 = static), `points`
/// the frame's projected labels (points outside the image are ignored). Returns frames = 1.
/// Throws riw::Error when `predicted` is empty or not CV_16UC1.
PointMetricCounts countPointMetrics(const cv::Mat& predicted, const std::vector<ProjectedLabel>& points,
                                    const PointMetricConfig& config = {});

}  // namespace riw
