#include <riw/riwnet/attention.hpp>

#include <riw/core/error.hpp>
#include <riw/riwnet/state_dict.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace riw::riwnet {

namespace {

namespace nn = torch::nn;

constexpr double kPi = 3.14159265358979323846;

void checkPositive(const char* module, const char* what, int64_t value) {
  if (value <= 0) throw Error(std::string(module) + ": " + what + " must be positive, got " + std::to_string(value));
}

void checkFeatureMap(const char* module, const torch::Tensor& x, int64_t channels) {
  if (x.dim() != 4 || x.size(1) != channels)
    throw Error(std::string(module) + ": expected a feature map [B, " + std::to_string(channels) + ", H, W], got " +
                shapeString(x.sizes()));
}

/// 1-D orthonormal DCT-II basis vector B(f, p, P), p = 0..P-1 (FcaNet's build_filter).
torch::Tensor dctBasis(int64_t frequency, int64_t length) {
  const torch::Tensor p = torch::arange(length, torch::kFloat64);
  const double scale = (frequency == 0 ? 1.0 : std::sqrt(2.0)) / std::sqrt(static_cast<double>(length));
  return torch::cos(p.add(0.5).mul_(kPi * static_cast<double>(frequency) / static_cast<double>(length))).mul_(scale);
}

}  // namespace

// ---- CBAM ----

ChannelAttentionImpl::ChannelAttentionImpl(int64_t channels, int64_t reduction) : channels_(channels) {
  checkPositive("ChannelAttention", "channels", channels);
  checkPositive("ChannelAttention", "reduction", reduction);
  const int64_t hidden = std::max<int64_t>(channels / reduction, 1);
  // Index 0 is the reference's Flatten (no parameters), kept so the names are mlp.1 and mlp.3.
  mlp = register_module("mlp", nn::Sequential(nn::Flatten(), nn::Linear(channels, hidden), nn::ReLU(),
                                              nn::Linear(hidden, channels)));
}

torch::Tensor ChannelAttentionImpl::forward(const torch::Tensor& x) {
  checkFeatureMap("ChannelAttention", x, channels_);
  const int64_t batch = x.size(0);
  // Both descriptors in one batch [2B, C] so the shared MLP runs once.
  // Pooling ops as the reference (avg_pool2d / max_pool2d over the whole map): their backward
  // scatters through indices, while amax's backward (an equality mask) cost ~18 ms per call here.
  const torch::Tensor avg = torch::adaptive_avg_pool2d(x, {1, 1}).flatten(1);
  const torch::Tensor max = std::get<0>(torch::adaptive_max_pool2d(x, {1, 1})).flatten(1);
  const torch::Tensor attention = mlp->forward(torch::cat({avg, max}, 0));
  const torch::Tensor scale = (attention.narrow(0, 0, batch) + attention.narrow(0, batch, batch)).sigmoid_();
  return x * scale.view({batch, channels_, 1, 1});
}

BasicConvImpl::BasicConvImpl(int64_t in_channels, int64_t out_channels, int64_t kernel_size, int64_t padding)
    : conv(register_module("conv", nn::Conv2d(nn::Conv2dOptions(in_channels, out_channels, kernel_size)
                                                  .padding(padding)
                                                  .bias(false)))),
      bn(register_module("bn", nn::BatchNorm2d(nn::BatchNorm2dOptions(out_channels).eps(1e-5).momentum(0.01)))) {}

torch::Tensor BasicConvImpl::forward(const torch::Tensor& x) { return bn(conv(x)); }

SpatialAttentionImpl::SpatialAttentionImpl() : spatial(register_module("spatial", BasicConv(2, 1, 7, 3))) {}

torch::Tensor SpatialAttentionImpl::forward(const torch::Tensor& x) {
  if (x.dim() != 4) throw Error("SpatialAttention: expected a feature map [B, C, H, W], got " + shapeString(x.sizes()));
  // torch.max(x, 1) as the reference's ChannelPool (index backward, unlike amax's).
  const torch::Tensor pooled = torch::cat({std::get<0>(x.max(1, /*keepdim=*/true)), x.mean(1, /*keepdim=*/true)}, 1);
  return x * spatial(pooled).sigmoid_();  // [B,1,H,W] broadcast over channels
}

CBAMImpl::CBAMImpl(int64_t channels, int64_t reduction)
    : channel_gate(register_module("ChannelGate", ChannelAttention(channels, reduction))),
      spatial_gate(register_module("SpatialGate", SpatialAttention())) {}

torch::Tensor CBAMImpl::forward(const torch::Tensor& x) { return spatial_gate(channel_gate(x)); }

// ---- FcaNet ----

torch::Tensor dctFilters(int64_t height, int64_t width, const std::vector<std::pair<int, int>>& freqs, int64_t channels) {
  checkPositive("dctFilters", "height", height);
  checkPositive("dctFilters", "width", width);
  checkPositive("dctFilters", "channels", channels);
  const auto groups = static_cast<int64_t>(freqs.size());
  if (groups == 0 || channels % groups != 0)
    throw Error("dctFilters: " + std::to_string(channels) + " channels do not split into " + std::to_string(groups) +
                " frequency groups");
  const int64_t group_size = channels / groups;
  torch::Tensor filters = torch::empty({channels, height, width}, torch::kFloat32);
  for (int64_t g = 0; g < groups; ++g) {
    const auto [u, v] = freqs[static_cast<size_t>(g)];
    if (u < 0 || u >= height || v < 0 || v >= width)
      throw Error("dctFilters: frequency (" + std::to_string(u) + ", " + std::to_string(v) + ") outside the " +
                  std::to_string(height) + "x" + std::to_string(width) + " grid");
    const torch::Tensor filter = torch::outer(dctBasis(u, height), dctBasis(v, width));  // separable 2-D basis
    filters.narrow(0, g * group_size, group_size).copy_(filter.unsqueeze(0).expand({group_size, height, width}));
  }
  return filters;
}

std::vector<std::pair<int, int>> top16Frequencies(int64_t height, int64_t width) {
  if (height < 7 || width < 7)
    throw Error("FcaNet frequencies need a DCT grid of at least 7x7, got " + std::to_string(height) + "x" +
                std::to_string(width));
  // FcaNet's top16 in the 7x7 frequency space (get_freq_indices('top16')): (u, v) per group.
  static constexpr int kTopU[16] = {0, 0, 6, 0, 0, 1, 1, 4, 5, 1, 3, 0, 0, 0, 3, 2};
  static constexpr int kTopV[16] = {0, 1, 0, 5, 2, 0, 2, 0, 0, 6, 0, 4, 6, 3, 5, 2};
  const int scale_u = static_cast<int>(height / 7), scale_v = static_cast<int>(width / 7);
  std::vector<std::pair<int, int>> freqs;
  for (int i = 0; i < 16; ++i) freqs.emplace_back(kTopU[i] * scale_u, kTopV[i] * scale_v);
  return freqs;
}

MultiSpectralDCTLayerImpl::MultiSpectralDCTLayerImpl(torch::Tensor filters)
    : weight(register_buffer("weight", std::move(filters))) {}

torch::Tensor MultiSpectralDCTLayerImpl::forward(const torch::Tensor& x) { return (x * weight).sum({2, 3}); }

MultiSpectralAttentionImpl::MultiSpectralAttentionImpl(int64_t channels, int64_t dct_height, int64_t dct_width,
                                                       int64_t reduction)
    : channels_(channels), dct_height_(dct_height), dct_width_(dct_width) {
  checkPositive("MultiSpectralAttention", "channels", channels);
  checkPositive("MultiSpectralAttention", "reduction", reduction);
  if (channels % 16 != 0)
    throw Error("MultiSpectralAttention: channels must be a multiple of 16 (one group per frequency), got " +
                std::to_string(channels));
  dct_layer = register_module(
      "dct_layer", MultiSpectralDCTLayer(dctFilters(dct_height, dct_width, top16Frequencies(dct_height, dct_width), channels)));
  const int64_t hidden = std::max<int64_t>(channels / reduction, 1);
  fc = register_module("fc", nn::Sequential(nn::Linear(nn::LinearOptions(channels, hidden).bias(false)), nn::ReLU(),
                                            nn::Linear(nn::LinearOptions(hidden, channels).bias(false)), nn::Sigmoid()));
}

torch::Tensor MultiSpectralAttentionImpl::forward(const torch::Tensor& x) {
  checkFeatureMap("MultiSpectralAttention", x, channels_);
  const bool on_grid = x.size(2) == dct_height_ && x.size(3) == dct_width_;
  const torch::Tensor pooled = on_grid ? x : torch::adaptive_avg_pool2d(x, {dct_height_, dct_width_});
  const torch::Tensor scale = fc->forward(dct_layer(pooled));  // [B, C]
  return x * scale.view({x.size(0), channels_, 1, 1});
}

}  // namespace riw::riwnet
