#pragma once
// Attention blocks for RiWNet's feature maps, submodule names as the reference implementations so
// their state dicts map 1:1:
//  - CBAM (Woo et al., ECCV 2018; Jongchan/attention-module MODELS/cbam.py): channel gate, then
//    spatial gate.
//  - FcaNet multi-spectral channel attention (Qin et al., ICCV 2021; cfzd/FcaNet model/layer.py):
//    SE-style attention whose squeeze is a set of 2-D DCT frequencies instead of only the mean.
#include <torch/torch.h>

#include <cstdint>
#include <utility>
#include <vector>

namespace riw::riwnet {

/// CBAM channel gate (paper eq. 2): avg- and max-pooled descriptors through ONE shared MLP
/// ("mlp" = Flatten, Linear(C, C/r), ReLU, Linear(C/r, C): names mlp.1.*, mlp.3.*), summed,
/// sigmoid, scales x. Hidden width max(C/r, 1). Bad channels/reduction -> riw::Error.
class ChannelAttentionImpl : public torch::nn::Module {
 public:
  explicit ChannelAttentionImpl(int64_t channels, int64_t reduction = 16);
  torch::Tensor forward(const torch::Tensor& x);  // [B,C,H,W] -> [B,C,H,W]

 private:
  int64_t channels_;
  torch::nn::Sequential mlp{nullptr};
};
TORCH_MODULE(ChannelAttention);

/// The reference's BasicConv as its spatial gate builds it: conv (no bias) then BatchNorm
/// (eps 1e-5, momentum 0.01), no ReLU. Names conv.*, bn.*.
class BasicConvImpl : public torch::nn::Module {
 public:
  BasicConvImpl(int64_t in_channels, int64_t out_channels, int64_t kernel_size, int64_t padding);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::nn::Conv2d conv{nullptr};
  torch::nn::BatchNorm2d bn{nullptr};
};
TORCH_MODULE(BasicConv);

/// CBAM spatial gate (paper eq. 3): [channel max, channel mean] (the reference ChannelPool's
/// order) -> "spatial" BasicConv 7x7 (padding 3, 1 output) -> sigmoid, scales x.
class SpatialAttentionImpl : public torch::nn::Module {
 public:
  SpatialAttentionImpl();
  torch::Tensor forward(const torch::Tensor& x);  // [B,C,H,W] -> [B,C,H,W]

 private:
  BasicConv spatial{nullptr};
};
TORCH_MODULE(SpatialAttention);

/// CBAM: channel gate then spatial gate, submodules "ChannelGate" and "SpatialGate".
class CBAMImpl : public torch::nn::Module {
 public:
  explicit CBAMImpl(int64_t channels, int64_t reduction = 16);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  ChannelAttention channel_gate{nullptr};
  SpatialAttention spatial_gate{nullptr};
};
TORCH_MODULE(CBAM);

/// FcaNet 2-D DCT basis: filter[c, h, w] for a `height` x `width` grid; channels split into
/// freqs.size() equal groups, group g uses frequency pair freqs[g] = (u, v) (u along height):
/// B(u,h,H) B(v,w,W) with B(f,p,P) = cos(pi f (p + 0.5) / P) / sqrt(P), times sqrt(2) when f != 0
/// (orthonormal DCT-II). Float32. Channels not a multiple of the groups, or a frequency outside
/// [0, H) x [0, W) -> riw::Error.
torch::Tensor dctFilters(int64_t height, int64_t width, const std::vector<std::pair<int, int>>& freqs, int64_t channels);

/// FcaNet's 'top16' frequency pairs for a 7x7 grid, scaled by (height/7, width/7) (integer
/// division, as the reference) to the grid size. A grid under 7x7 -> riw::Error (the reference
/// would silently collapse every pair to (0, 0)).
std::vector<std::pair<int, int>> top16Frequencies(int64_t height, int64_t width);

/// The fixed DCT filters as the reference's MultiSpectralDCTLayer: buffer "weight" [C, H, W];
/// forward(x [B,C,H,W]) = sum over h, w of x * weight -> [B, C].
class MultiSpectralDCTLayerImpl : public torch::nn::Module {
 public:
  explicit MultiSpectralDCTLayerImpl(torch::Tensor filters);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::Tensor weight;
};
TORCH_MODULE(MultiSpectralDCTLayer);

/// FcaNet multi-spectral channel attention with the top16 frequencies:
/// x * sigmoid(fc(dct_layer(pooled))), pooled = x adaptive-avg-pooled to the DCT grid when its
/// size differs; fc = Sequential(Linear(C, C/r, no bias), ReLU, Linear(C/r, C, no bias), Sigmoid)
/// (names fc.0.weight, fc.2.weight), hidden width max(C/r, 1).
/// channels not divisible by 16 (the 16 frequency groups), or a grid under 7x7 -> riw::Error.
class MultiSpectralAttentionImpl : public torch::nn::Module {
 public:
  /// dct_height/dct_width: the DCT grid (a multiple of 7 recommended; FcaNet uses the map size).
  MultiSpectralAttentionImpl(int64_t channels, int64_t dct_height, int64_t dct_width, int64_t reduction = 16);
  torch::Tensor forward(const torch::Tensor& x);  // [B,C,H,W] -> [B,C,H,W]

 private:
  int64_t channels_, dct_height_, dct_width_;
  MultiSpectralDCTLayer dct_layer{nullptr};
  torch::nn::Sequential fc{nullptr};
};
TORCH_MODULE(MultiSpectralAttention);

}  // namespace riw::riwnet
