#include <riw/core/error.hpp>
#include <riw/riwnet/head.hpp>

#include <cmath>
#include <string>

namespace riw::riwnet {

namespace F = torch::nn::functional;

namespace {
constexpr int64_t kGroups = 32;  // GroupNorm(32), as the reference's norm_cfg

void requireGroupDivisible(int64_t channels, const char* what) {
  if (channels <= 0 || channels % kGroups != 0)
    throw Error(std::string("SOLOv2 head: ") + what + " = " + std::to_string(channels) + " must be a positive multiple of 32 (GroupNorm(32))");
}

torch::Tensor bilinear(const torch::Tensor& x, std::vector<int64_t> size) {
  return F::interpolate(x, F::InterpolateFuncOptions().size(size).mode(torch::kBilinear).align_corners(false));
}

void requireFeatures(const std::vector<torch::Tensor>& feats, size_t count, int64_t channels, const char* who) {
  if (feats.size() < count) throw Error(std::string(who) + ": needs " + std::to_string(count) + " feature levels, got " + std::to_string(feats.size()));
  for (size_t i = 0; i < count; ++i)
    if (feats[i].dim() != 4 || feats[i].size(1) != channels)
      throw Error(std::string(who) + ": feature level " + std::to_string(i) + " must be [B, " + std::to_string(channels) + ", H, W]");
}
}  // namespace

void validateHeadConfig(const HeadConfig& c) {
  const size_t levels = c.grids.size();
  if (levels < 2 || c.strides.size() != levels || c.scale_ranges.size() != levels)
    throw Error("SOLOv2 head: grids, strides and scale_ranges need the same length (>= 2)");
  for (size_t i = 0; i < levels; ++i)
    if (c.grids[i] <= 0 || c.strides[i] <= 0 || c.scale_ranges[i].first > c.scale_ranges[i].second)
      throw Error("SOLOv2 head: level " + std::to_string(i) + " needs grid > 0, stride > 0 and scale range lo <= hi");
  if (c.in_channels <= 0 || c.num_classes <= 0 || c.stacked_convs <= 0)
    throw Error("SOLOv2 head: in_channels, num_classes and stacked_convs must be positive");
  if (!(c.prior_prob > 0.0 && c.prior_prob < 1.0)) throw Error("SOLOv2 head: prior_prob must lie in (0, 1)");
  requireGroupDivisible(c.channels, "channels");
  requireGroupDivisible(c.kernel_channels, "kernel_channels");
  requireGroupDivisible(c.mask_mid_channels, "mask_mid_channels");
}

torch::Tensor coordinateChannels(const torch::Tensor& x) {
  const auto opts = x.options();
  const torch::Tensor xs = torch::linspace(-1, 1, x.size(-1), opts).view({1, 1, 1, -1}).expand({x.size(0), 1, x.size(-2), x.size(-1)});
  const torch::Tensor ys = torch::linspace(-1, 1, x.size(-2), opts).view({1, 1, -1, 1}).expand({x.size(0), 1, x.size(-2), x.size(-1)});
  return torch::cat({xs, ys}, 1);
}

ConvNormReluImpl::ConvNormReluImpl(int64_t in_channels, int64_t out_channels, int64_t kernel_size) {
  conv = register_module("conv", torch::nn::Conv2d(torch::nn::Conv2dOptions(in_channels, out_channels, kernel_size)
                                                       .padding(kernel_size / 2).bias(false)));
  gn = register_module("gn", torch::nn::GroupNorm(kGroups, out_channels));
  torch::nn::init::normal_(conv->weight, 0.0, 0.01);  // reference init_weights: normal_init(std=0.01)
}

torch::Tensor ConvNormReluImpl::forward(const torch::Tensor& x) { return torch::relu(gn(conv(x))); }

SOLOv2HeadImpl::SOLOv2HeadImpl(const HeadConfig& config) : config_(config) {
  validateHeadConfig(config_);
  kernel_convs = register_module("kernel_convs", torch::nn::ModuleList());
  cate_convs = register_module("cate_convs", torch::nn::ModuleList());
  for (int64_t i = 0; i < config_.stacked_convs; ++i) {
    const int64_t in = i == 0 ? config_.in_channels : config_.channels;
    kernel_convs->push_back(ConvNormRelu(i == 0 ? in + 2 : in, config_.channels, 3));  // + CoordConv
    cate_convs->push_back(ConvNormRelu(in, config_.channels, 3));
  }
  solo_kernel = register_module("solo_kernel", torch::nn::Conv2d(torch::nn::Conv2dOptions(config_.channels, config_.kernel_channels, 3).padding(1)));
  solo_cate = register_module("solo_cate", torch::nn::Conv2d(torch::nn::Conv2dOptions(config_.channels, config_.num_classes, 3).padding(1)));
  torch::NoGradGuard no_grad;
  torch::nn::init::normal_(solo_kernel->weight, 0.0, 0.01);
  torch::nn::init::zeros_(solo_kernel->bias);
  torch::nn::init::normal_(solo_cate->weight, 0.0, 0.01);
  // Focal loss prior: every cell starts at foreground probability prior_prob.
  solo_cate->bias.fill_(-std::log((1.0 - config_.prior_prob) / config_.prior_prob));
}

std::pair<std::vector<torch::Tensor>, std::vector<torch::Tensor>> SOLOv2HeadImpl::forward(const std::vector<torch::Tensor>& feats) {
  const size_t levels = config_.grids.size();
  requireFeatures(feats, levels, config_.in_channels, "SOLOv2 head");
  if (feats.size() != levels) throw Error("SOLOv2 head: expects exactly " + std::to_string(levels) + " feature levels (P2..P6)");
  std::vector<torch::Tensor> category, kernels;
  for (size_t l = 0; l < levels; ++l) {
    const torch::Tensor input = levelInput(feats, l);
    category.push_back(categoryLogits(input));
    kernels.push_back(solo_kernel(kernelFeatures(input)));
  }
  return {category, kernels};
}

torch::Tensor SOLOv2HeadImpl::levelInput(const std::vector<torch::Tensor>& feats, size_t l) const {
  torch::Tensor x = feats[l];
  if (l == 0)
    x = F::interpolate(x, F::InterpolateFuncOptions().scale_factor(std::vector<double>{0.5, 0.5}).mode(torch::kBilinear).align_corners(false).recompute_scale_factor(false));
  else if (l + 1 == config_.grids.size())
    x = bilinear(x, {feats[l - 1].size(2), feats[l - 1].size(3)});
  const int64_t grid = config_.grids[l];
  return bilinear(torch::cat({x, coordinateChannels(x)}, 1), {grid, grid});
}

torch::Tensor SOLOv2HeadImpl::categoryLogits(const torch::Tensor& level_input) {
  torch::Tensor cate_feat = level_input.slice(1, 0, config_.in_channels).contiguous();
  for (const auto& layer : *cate_convs) cate_feat = layer->as<ConvNormRelu>()->forward(cate_feat);
  return solo_cate(cate_feat);
}

torch::Tensor SOLOv2HeadImpl::kernelFeatures(const torch::Tensor& level_input) {
  torch::Tensor kernel_feat = level_input;
  for (const auto& layer : *kernel_convs) kernel_feat = layer->as<ConvNormRelu>()->forward(kernel_feat);
  return kernel_feat;
}

torch::Tensor SOLOv2HeadImpl::kernelsAt(const torch::Tensor& kernel_features, const torch::Tensor& cells) {
  const int64_t cells_in_level = kernel_features.size(2) * kernel_features.size(3);
  // Many cells: the convolution (oneDNN, ~300 GFLOP/s here) beats the matrix product (~40).
  if (cells.numel() * 8 > cells_in_level)
    return solo_kernel(kernel_features.narrow(0, 0, 1))[0].flatten(1).index_select(1, cells);
  // Few cells: their 3x3 neighbourhoods ([channels*9, K]) times the conv's weights, exactly
  // solo_kernel's output at those cells.
  const torch::Tensor patches = F::unfold(kernel_features.narrow(0, 0, 1), F::UnfoldFuncOptions(3).padding(1))[0].index_select(1, cells);
  return torch::addmm(solo_kernel->bias.unsqueeze(1), solo_kernel->weight.reshape({solo_kernel->weight.size(0), -1}), patches);
}

MaskFeatureHeadImpl::MaskFeatureHeadImpl(const HeadConfig& config) : in_channels_(config.in_channels) {
  validateHeadConfig(config);
  const int64_t mid = config.mask_mid_channels;
  convs_all_levels = register_module("convs_all_levels", torch::nn::ModuleList());
  for (int64_t level = 0; level < 4; ++level) {
    torch::nn::Sequential stages;
    if (level == 0) stages->push_back("conv0", ConvNormRelu(config.in_channels, mid, 3));
    for (int64_t j = 0; j < level; ++j) {
      const int64_t in = j > 0 ? mid : (level == 3 ? config.in_channels + 2 : config.in_channels);
      stages->push_back("conv" + std::to_string(j), ConvNormRelu(in, mid, 3));
      stages->push_back("upsample" + std::to_string(j),
                        torch::nn::Upsample(torch::nn::UpsampleOptions().scale_factor(std::vector<double>{2.0, 2.0})
                                                .mode(torch::kBilinear).align_corners(false)));
    }
    convs_all_levels->push_back(stages);
  }
  conv_pred = register_module("conv_pred", torch::nn::Sequential(ConvNormRelu(mid, config.kernel_channels, 1)));
}

torch::Tensor MaskFeatureHeadImpl::forward(const std::vector<torch::Tensor>& feats) {
  requireFeatures(feats, 4, in_channels_, "mask feature head");
  torch::Tensor sum;
  for (size_t level = 0; level < 4; ++level) {
    torch::Tensor x = feats[level];
    if (level == 3) x = torch::cat({x, coordinateChannels(x)}, 1);  // CoordConv on the coarsest level
    torch::Tensor y = convs_all_levels[level]->as<torch::nn::Sequential>()->forward(x);
    if (sum.defined() && y.sizes() != sum.sizes())
      throw Error("mask feature head: P" + std::to_string(level + 2) + " x" + std::to_string(1 << level) + " does not match P2's size (input not divisible by 32?)");
    sum = sum.defined() ? sum + y : y;
  }
  return conv_pred->forward(sum);
}

}  // namespace riw::riwnet
