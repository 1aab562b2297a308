#pragma once
// RiWNet's image backbone: ResNet (He et al. 2016) in torchvision's layout, v1.5 (stride on the
// bottleneck's 3x3 conv), with parameter and buffer names exactly torchvision's (conv1, bn1,
// layer1.0.conv1, layer2.0.downsample.0, ...) so ImageNet weights load with loadStateDict.
// No avgpool / fc: forward returns the four stage outputs C2..C5.
#include <riw/riwnet/state_dict.hpp>

#include <torch/torch.h>

#include <cstdint>
#include <vector>

namespace riw::riwnet {

struct BackboneConfig {
  int depth = 18;             // 18, 34, 50, 101 (others -> riw::Error)
  double width = 0.5;         // width multiplier: stem and stage widths 64,128,256,512 times width (rounded, >= 8)
  bool frozen_bn = false;     // BatchNorm layers stay in eval mode and their weight/bias do not train
  bool channels_last = true;  // compute in NHWC memory (weights and activations): MKL-DNN convs run
                              // without layout reorders (R18 w0.5, 2 x 188x621, 1 thread: 1.4-2x
                              // faster, 3-4x with fuseBatchNorm); the outputs are still NCHW
                              // contiguous (4 small copies), so callers see no difference
};

class ResNetImpl : public torch::nn::Module {
 public:
  /// Bad depth or width -> riw::Error. Initialised like torchvision: convs kaiming_normal
  /// (fan_out, relu), BN weight 1 and bias 0.
  explicit ResNetImpl(const BackboneConfig& config);

  /// x [B,3,H,W] (already normalised) -> {C2, C3, C4, C5} at strides 4, 8, 16, 32
  /// (each spatial size is the previous one halved, rounding up), NCHW contiguous.
  std::vector<torch::Tensor> forward(const torch::Tensor& x);

  /// Channels of C2..C5 (e.g. 32,64,128,256 for R18 width 0.5; 128,256,512,1024 for R50 width 0.5).
  std::vector<int64_t> outChannels() const { return out_channels_; }

  const BackboneConfig& config() const { return config_; }

  /// Module::train, but BatchNorm layers stay in eval mode when frozen_bn. After
  /// fuseBatchNorm, train(true) -> riw::Error.
  void train(bool on = true) override;

  /// Inference only, irreversible: folds every BatchNorm (its running statistics) into the conv
  /// before it (W' = W s, b' = beta - mean s, s = gamma / sqrt(var + eps)) and removes the BN
  /// layers, so each conv+BN is one conv. Call after loading weights: the state dict then has
  /// conv biases and no bn entries. Puts the module in eval mode. (R18 w0.5, 2 x 188x621,
  /// 1 thread, channels_last: ~58 -> ~35 ms; LibTorch 1.13's eval BN is slow on NHWC.)
  void fuseBatchNorm();
  bool batchNormFused() const { return fused_; }

 private:
  BackboneConfig config_;
  bool fused_ = false;
  std::vector<int64_t> out_channels_;
  torch::nn::Conv2d conv1{nullptr};
  torch::nn::BatchNorm2d bn1{nullptr};
  torch::nn::Sequential layer1{nullptr}, layer2{nullptr}, layer3{nullptr}, layer4{nullptr};
};
TORCH_MODULE(ResNet);

}  // namespace riw::riwnet
