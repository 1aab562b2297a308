#pragma once
// RiWNet's instance head: SOLOv2 (Wang et al., "SOLOv2: Dynamic and Fast Instance Segmentation",
// NeurIPS 2020). Each level's S x S grid predicts per cell a category score and a dynamic 1x1
// kernel; the unified mask feature branch gives E feature maps at 1/4 input resolution; the mask
// of cell k is sigmoid(kernel_k * mask_features) (paper Sec. 3.2). Module names follow the
// reference implementation (WXinlong/SOLO: SOLOv2Head, MaskFeatHead) so state dicts map 1:1.
#include <torch/torch.h>

#include <cstdint>
#include <utility>
#include <vector>

namespace riw::riwnet {

struct HeadConfig {
  int64_t in_channels = 64;          // neck output channels
  int64_t num_classes = 1;           // foreground classes (moving car by default); background = num_classes
  int64_t channels = 256;            // seg_feat_channels of the category/kernel branches
  int64_t stacked_convs = 2;         // convs per branch ("light": 2; reference full model: 4)
  int64_t kernel_channels = 128;     // E: dynamic kernel size (1x1 kernels) = mask feature channels
  int64_t mask_mid_channels = 128;   // mask feature branch inner channels
  std::vector<int64_t> grids{40, 36, 24, 16, 12};  // S per level
  std::vector<int64_t> strides{8, 8, 16, 32, 32};  // per level; inference drops masks with area (1/4 res) <= stride
  /// sqrt(box area) in input pixels that a level takes (inclusive; ranges overlap).
  std::vector<std::pair<double, double>> scale_ranges{{1, 56}, {28, 112}, {56, 224}, {112, 448}, {224, 896}};
  double sigma = 0.2;                // centre region = sigma x box (paper Sec. 3.3.1)
  double prior_prob = 0.01;          // category bias init, -log((1-p)/p) (focal loss paper Sec. 4.1)
};

/// Throws riw::Error when the level lists differ in length, a size is not positive, or a
/// GroupNorm(32) channel count is not divisible by 32.
void validateHeadConfig(const HeadConfig& config);

struct HeadOutput {
  std::vector<torch::Tensor> category;  // per level [B, num_classes, S, S] logits
  std::vector<torch::Tensor> kernels;   // per level [B, E, S, S]
  torch::Tensor mask_features;          // [B, E, H/4, W/4]
};

/// 3x3 (or 1x1) conv without bias + GroupNorm(32) + ReLU: mmcv's ConvModule ("conv", "gn").
class ConvNormReluImpl : public torch::nn::Module {
 public:
  ConvNormReluImpl(int64_t in_channels, int64_t out_channels, int64_t kernel_size);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::nn::Conv2d conv{nullptr};
  torch::nn::GroupNorm gn{nullptr};
};
TORCH_MODULE(ConvNormRelu);

/// Category and kernel branches (reference SOLOv2Head).
class SOLOv2HeadImpl : public torch::nn::Module {
 public:
  explicit SOLOv2HeadImpl(const HeadConfig& config);
  /// feats = P2..P6 (strides 4..64). P2 is downsampled x0.5 and P6 resized to P5's size
  /// (reference split_feats); the kernel branch input gets two CoordConv channels; each level
  /// is resized to S x S; the category branch uses the resized features without the coords.
  /// Returns (category logits per level [B, C, S, S], kernels per level [B, E, S, S]).
  std::pair<std::vector<torch::Tensor>, std::vector<torch::Tensor>> forward(const std::vector<torch::Tensor>& feats);

  /// The pieces of forward, one level at a time (inference runs the kernel branch only where
  /// the category branch found candidates):
  /// level's input at S x S with the two coordinate channels, [B, in + 2, S, S];
  torch::Tensor levelInput(const std::vector<torch::Tensor>& feats, size_t level) const;
  /// category logits [B, C, S, S] of a level input;
  torch::Tensor categoryLogits(const torch::Tensor& level_input);
  /// kernel-branch features before solo_kernel, [B, channels, S, S];
  torch::Tensor kernelFeatures(const torch::Tensor& level_input);
  /// solo_kernel (3x3 conv) evaluated only at `cells` (flat i*S+j of image 0): [E, K].
  torch::Tensor kernelsAt(const torch::Tensor& kernel_features, const torch::Tensor& cells);

 private:
  HeadConfig config_;
  torch::nn::ModuleList kernel_convs, cate_convs;
  torch::nn::Conv2d solo_kernel{nullptr}, solo_cate{nullptr};
};
TORCH_MODULE(SOLOv2Head);

/// Unified mask feature branch (reference MaskFeatHead, start_level 0, end_level 3): level i
/// (P2..P5) gets i conv+x2-upsample stages (one conv for P2), the sum goes through a 1x1
/// ConvModule to E channels at 1/4 input resolution.
class MaskFeatureHeadImpl : public torch::nn::Module {
 public:
  explicit MaskFeatureHeadImpl(const HeadConfig& config);
  /// Uses feats[0..3] (P2..P5); CoordConv channels are added to P5 as in the reference.
  torch::Tensor forward(const std::vector<torch::Tensor>& feats);

 private:
  int64_t in_channels_;
  torch::nn::ModuleList convs_all_levels;
  torch::nn::Sequential conv_pred{nullptr};
};
TORCH_MODULE(MaskFeatureHead);

/// Two channels (x, y) of linspace(-1, 1) coordinates, [B, 2, H, W], like x's dtype and device.
torch::Tensor coordinateChannels(const torch::Tensor& x);

}  // namespace riw::riwnet
