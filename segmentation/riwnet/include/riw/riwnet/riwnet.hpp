#pragma once
// RiWNet (Wang et al., section III): frames t and t+1 go through one ResNet backbone and one
// neck; a ConvLSTM cell per temporal level takes P(t+1), then P(t), and its output replaces
// P(t) (III-B); the SOLOv2 head segments frame t's moving instances (III-C).
#include <riw/core/point_cloud.hpp>
#include <riw/riwnet/backbone.hpp>
#include <riw/riwnet/config.hpp>
#include <riw/riwnet/conv_lstm.hpp>
#include <riw/riwnet/head.hpp>
#include <riw/riwnet/losses.hpp>
#include <riw/riwnet/necks.hpp>
#include <riw/riwnet/postprocess.hpp>
#include <riw/riwnet/targets.hpp>

#include <torch/torch.h>

#include <memory>
#include <vector>

namespace riw::riwnet {

/// P2..P6 of one frame after backbone and neck (before temporal fusion): what can be reused
/// as the next call's frame t when the next keyframe is this call's frame t+1.
using FrameFeatures = std::vector<torch::Tensor>;

struct RiWNetOutput {
  HeadOutput head;             // frame t
  FrameFeatures features_t1;   // frame t+1's P2..P6 (empty when temporal is off)
};

/// Instances of one image at its original size.
struct Prediction {
  torch::Tensor masks;   // [N, H, W] bool
  torch::Tensor scores;  // [N] float, descending
  torch::Tensor labels;  // [N] int64
};

class RiWNetImpl : public torch::nn::Module {
 public:
  explicit RiWNetImpl(const RiWNetConfig& config);
  const RiWNetConfig& config() const { return config_; }
  /// Replaces the inference thresholds (the architecture stays).
  void setInference(const InferenceConfig& inference);

  /// RGB [B,3,H,W] in [0,1] of any size -> resized to (height, width) (the configured input size
  /// by default), ImageNet-normalised, zero-padded to a multiple of input.pad_multiple.
  torch::Tensor prepare(const torch::Tensor& rgb) const;
  torch::Tensor prepare(const torch::Tensor& rgb, int64_t height, int64_t width) const;

  /// Backbone + neck of prepared images.
  FrameFeatures features(const torch::Tensor& prepared);
  /// One ConvLSTM step with P(t+1) then one with P(t) on every temporal level; other levels of
  /// frame t pass through.
  FrameFeatures fuseTemporal(const FrameFeatures& t, const FrameFeatures& t1);
  /// The SOLOv2 head on a (fused) pyramid.
  HeadOutput head(const FrameFeatures& p);
  /// The head as inference needs it (image 0 only): the category branch everywhere, the kernel
  /// branch only on levels with candidate cells (score >= inference.score_threshold) and its
  /// last conv only at those cells, the mask features only when there is a candidate at all.
  /// Post-processing gives exactly what it gives on head(p); other kernels are left zero.
  HeadOutput candidateHead(const FrameFeatures& p);

  /// The head as training needs it: the kernel branch only on levels where some image has a
  /// positive cell, solo_kernel only at the positive cells (the loss reads no other kernel).
  /// The loss and its gradients equal those of head(p); other kernels are left zero.
  HeadOutput trainingHead(const FrameFeatures& p, const std::vector<std::vector<LevelTargets>>& targets);

  /// The whole network on prepared images. `features_t`, when given, stands for frame t's
  /// backbone + neck (a previous call's features_t1). prepared_t1 is ignored when temporal is off.
  RiWNetOutput forward(const torch::Tensor& prepared_t, const torch::Tensor& prepared_t1,
                       const FrameFeatures& features_t = {});

  /// SOLOv2 losses of a batch of prepared pairs; gt[b] holds frame t's masks at the prepared size.
  LossTerms loss(const torch::Tensor& prepared_t, const torch::Tensor& prepared_t1, const std::vector<GroundTruth>& gt);

  /// Inference on one pair, RGB [1,3,H,W] in [0,1] (frame t+1 may be undefined when temporal
  /// is off). With `reuse`: on entry, features of frame t from the previous call (or empty); on
  /// exit, frame t+1's features. Masks come back at H x W.
  Prediction predict(const torch::Tensor& rgb_t, const torch::Tensor& rgb_t1, FrameFeatures* reuse = nullptr);

  /// Soft masks at the padded input size -> boolean masks at the original image size.
  Prediction finish(const Instances& instances, int64_t height, int64_t width) const;

  ResNet backbone{nullptr};
  std::shared_ptr<NeckImpl> neck;
  torch::nn::ModuleDict temporal{nullptr};
  SOLOv2Head bbox_head{nullptr};
  MaskFeatureHead mask_feat_head{nullptr};

 private:
  /// Backbone + neck of both frames (one batched pass unless frame t's are given).
  std::pair<FrameFeatures, FrameFeatures> pairFeatures(const torch::Tensor& prepared_t, const torch::Tensor& prepared_t1,
                                                       const FrameFeatures& features_t);
  void checkImages(const torch::Tensor& rgb_t, const torch::Tensor& rgb_t1) const;
  RiWNetConfig config_;
  std::unique_ptr<SoloPostprocessor> postprocessor_;
};
TORCH_MODULE(RiWNet);

/// Instances scoring >= score_threshold as an id image, the segmenter interface's format: ids
/// 1..N by descending score, the higher-scoring instance owns overlapping pixels, and an
/// instance left without pixels gets no id. masks [N, H, W] (nonzero = inside), scores [N].
InstanceMasks paintInstances(const torch::Tensor& masks, const torch::Tensor& scores, double score_threshold);
/// paintInstances of a prediction.
InstanceMasks toInstanceMasks(const Prediction& prediction, double score_threshold);

/// ImageNet mean and std (RGB), applied inside the model.
constexpr float kImageNetMean[3] = {0.485f, 0.456f, 0.406f};
constexpr float kImageNetStd[3] = {0.229f, 0.224f, 0.225f};

}  // namespace riw::riwnet
