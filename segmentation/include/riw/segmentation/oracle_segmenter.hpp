#pragma once
// The oracle: ground-truth moving masks. Uses the dataset's moving_masks_2 image when there is
// one; otherwise projects SemanticKITTI moving-class points (252-259) into image_2 and grows
// each instance's projected points into a mask (morphological closing of splatted points).
#include <riw/segmentation/motion_segmenter.hpp>

namespace riw {

class OracleSegmenter final : public MotionSegmenter {
 public:
  /// Options: "splat_radius" (pixels, default 6) for projected labels.
  explicit OracleSegmenter(const SegmenterOptions& options = {});
  std::string name() const override { return "oracle"; }
  InstanceMasks segment(const cv::Mat& image_t, const cv::Mat& image_t1, const SegmentationContext& ctx) override;

 private:
  int splat_radius_ = 6;
};

/// Projects the moving-labelled points of `scan` into image i of `calib` (size of `like`) and
/// returns per-instance masks, each pixel within splat_radius of a projected point.
InstanceMasks masksFromLabels(const PointCloud& scan, const KittiCalibration& calib, cv::Size size, int splat_radius);

}  // namespace riw
