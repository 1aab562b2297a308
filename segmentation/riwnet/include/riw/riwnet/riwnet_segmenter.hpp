#pragma once
// The `riwnet` segmenter: RiWNet on a keyframe pair (image_t, image_t1) -> moving-car instance
// masks at image resolution. When the next call's image_t is this call's image_t1 (consecutive
// keyframes that are adjacent frames), frame t+1's backbone + neck features are reused.
//
// Options: model=PATH|default (a RiWNet model file; `default` = the shipped model),
//          score_threshold=0.3, mask_threshold=0.5, threads=N (0 = all cores),
//          lidar_refine=1|0: with the keyframe's scan and calibration in the context, each mask
//          is cut to the LiDAR cluster it covers (lidar_motion/mask_refinement.hpp),
//          static_check=0|1: and with the neighbour scans too (the segmenter asks for them), a
//          cut mask whose car-sized cluster stands still against them, or whose larger cluster
//          they do not see through, is dropped (static_check.hpp).
#include <riw/lidar_motion/mask_refinement.hpp>
#include <riw/lidar_motion/static_check.hpp>
#include <riw/riwnet/riwnet.hpp>
#include <riw/segmentation/motion_segmenter.hpp>

#include <string>

namespace riw::riwnet {

struct RiWNetSegmenterConfig {
  std::string model = "default";
  double score_threshold = 0.3;  // instances kept in the id image
  double mask_threshold = 0.5;   // soft mask -> pixels
  int threads = 0;
  bool lidar_refine = true;
  // Off by default: a car waiting at a junction stands still too, and SemanticKITTI labels it
  // moving (kitti-mini 08); see static_check.hpp and the README.
  bool static_check = false;  // only with lidar_refine: it judges the clusters the cut found
};

/// Parses SegmenterOptions; an unknown option or a bad value throws riw::Error naming it.
RiWNetSegmenterConfig riwnetConfigFromOptions(const SegmenterOptions& options);

/// The file `model=default` stands for (the model committed with the sources).
std::string defaultModelPath();

class RiWNetSegmenter final : public MotionSegmenter {
 public:
  /// Loads the model (errors name the file and, for a mismatch, the tensor).
  explicit RiWNetSegmenter(const RiWNetSegmenterConfig& config);
  std::string name() const override { return "riwnet"; }
  SegmenterNeeds needs() const override;
  InstanceMasks segment(const cv::Mat& image_t, const cv::Mat& image_t1, const SegmentationContext& ctx) override;
  /// Calls that reused the previous call's frame t+1 features (for tests and reports).
  size_t reusedFeatureCalls() const { return reused_; }
  /// What lidar_refine did on the calls so far.
  const lidar_motion::MaskRefinementCounts& refinementCounts() const { return refinement_; }
  /// What static_check did on the calls so far.
  const lidar_motion::StaticCheckCounts& staticCheckCounts() const { return static_check_; }

 private:
  RiWNetSegmenterConfig config_;
  RiWNet model_{nullptr};
  cv::Mat previous_t1_;    // the image whose features are cached
  FrameFeatures cached_;   // its P2..P6
  size_t reused_ = 0;
  lidar_motion::MaskRefinementCounts refinement_;
  lidar_motion::ContextNeighbours neighbours_;
  lidar_motion::StaticCheckCounts static_check_;
};

}  // namespace riw::riwnet
