#include <riw/riwnet/backbone.hpp>

#include <riw/core/error.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace riw::riwnet {

namespace {

namespace nn = torch::nn;

/// k x k conv, "same" padding for odd k, no bias (BN follows), as torchvision's conv3x3/conv1x1.
nn::Conv2d convNoBias(int64_t in, int64_t out, int64_t kernel, int64_t stride) {
  return nn::Conv2d(nn::Conv2dOptions(in, out, kernel).stride(stride).padding(kernel / 2).bias(false));
}

/// The projection shortcut: 1x1 conv + BN, registered as "downsample" (names downsample.0/.1).
nn::Sequential projection(int64_t in, int64_t out, int64_t stride) {
  return nn::Sequential(convNoBias(in, out, 1, stride), nn::BatchNorm2d(out));
}

/// conv then BN, or the conv alone once the BN was folded into it.
torch::Tensor convBn(nn::Conv2d& conv, nn::BatchNorm2d& bn, const torch::Tensor& x) {
  return bn.is_empty() ? conv(x) : bn(conv(x));
}

/// The conv with an eval-mode BN folded in: same geometry plus a bias, W' = W s,
/// b' = beta - mean s, s = gamma / sqrt(var + eps).
nn::Conv2d foldedConv(const nn::Conv2dImpl& conv, const nn::BatchNorm2dImpl& bn) {
  const auto& o = conv.options;
  nn::Conv2d folded(nn::Conv2dOptions(o.in_channels(), o.out_channels(), o.kernel_size())
                        .stride(o.stride())
                        .padding(o.padding())
                        .dilation(o.dilation())
                        .groups(o.groups())
                        .bias(true));
  torch::NoGradGuard no_grad;
  const torch::Tensor scale = bn.weight / torch::sqrt(bn.running_var + bn.options.eps());
  folded->weight.set_data(conv.weight * scale.view({-1, 1, 1, 1}));  // keeps the weight's memory format
  torch::Tensor bias = bn.bias - bn.running_mean * scale;
  if (conv.bias.defined()) bias += conv.bias * scale;
  folded->bias.set_data(bias);
  folded->eval();
  return folded;
}

/// Replaces `owner`'s conv `conv_name` by its fold with BN `bn_name`, and drops the BN.
void fuseChild(nn::Module& owner, nn::Conv2d& conv, const std::string& conv_name, nn::BatchNorm2d& bn,
               const std::string& bn_name) {
  conv = owner.replace_module(conv_name, foldedConv(*conv, *bn));
  owner.unregister_module(bn_name);
  bn = nullptr;
}

/// Sequential(conv, BN) -> Sequential(folded conv); the name stays "downsample".
void fuseProjection(nn::Module& owner, nn::Sequential& downsample) {
  if (downsample.is_empty()) return;
  nn::Conv2d folded = foldedConv(*downsample[0]->as<nn::Conv2dImpl>(), *downsample[1]->as<nn::BatchNorm2dImpl>());
  downsample = owner.replace_module("downsample", nn::Sequential(folded));
}

/// Two 3x3 convs (ResNet-18/34).
class BasicBlockImpl : public nn::Module {
 public:
  static constexpr int64_t kExpansion = 1;

  BasicBlockImpl(int64_t in, int64_t planes, int64_t stride)
      : conv1(register_module("conv1", convNoBias(in, planes, 3, stride))),
        bn1(register_module("bn1", nn::BatchNorm2d(planes))),
        conv2(register_module("conv2", convNoBias(planes, planes, 3, 1))),
        bn2(register_module("bn2", nn::BatchNorm2d(planes))) {
    if (stride != 1 || in != planes * kExpansion) downsample = register_module("downsample", projection(in, planes, stride));
  }

  torch::Tensor forward(const torch::Tensor& x) {
    torch::Tensor out = convBn(conv1, bn1, x).relu_();
    out = convBn(conv2, bn2, out);
    out += downsample.is_empty() ? x : downsample->forward(x);
    return out.relu_();
  }

  void fuseBatchNorm() {
    fuseChild(*this, conv1, "conv1", bn1, "bn1");
    fuseChild(*this, conv2, "conv2", bn2, "bn2");
    fuseProjection(*this, downsample);
  }

 private:
  nn::Conv2d conv1;
  nn::BatchNorm2d bn1;
  nn::Conv2d conv2;
  nn::BatchNorm2d bn2;
  nn::Sequential downsample{nullptr};
};
TORCH_MODULE(BasicBlock);

/// 1x1 reduce, 3x3 (carries the stride: torchvision's "ResNet v1.5"), 1x1 expand (ResNet-50/101).
class BottleneckImpl : public nn::Module {
 public:
  static constexpr int64_t kExpansion = 4;

  BottleneckImpl(int64_t in, int64_t planes, int64_t stride)
      : conv1(register_module("conv1", convNoBias(in, planes, 1, 1))),
        bn1(register_module("bn1", nn::BatchNorm2d(planes))),
        conv2(register_module("conv2", convNoBias(planes, planes, 3, stride))),
        bn2(register_module("bn2", nn::BatchNorm2d(planes))),
        conv3(register_module("conv3", convNoBias(planes, planes * kExpansion, 1, 1))),
        bn3(register_module("bn3", nn::BatchNorm2d(planes * kExpansion))) {
    if (stride != 1 || in != planes * kExpansion)
      downsample = register_module("downsample", projection(in, planes * kExpansion, stride));
  }

  torch::Tensor forward(const torch::Tensor& x) {
    torch::Tensor out = convBn(conv1, bn1, x).relu_();
    out = convBn(conv2, bn2, out).relu_();
    out = convBn(conv3, bn3, out);
    out += downsample.is_empty() ? x : downsample->forward(x);
    return out.relu_();
  }

  void fuseBatchNorm() {
    fuseChild(*this, conv1, "conv1", bn1, "bn1");
    fuseChild(*this, conv2, "conv2", bn2, "bn2");
    fuseChild(*this, conv3, "conv3", bn3, "bn3");
    fuseProjection(*this, downsample);
  }

 private:
  nn::Conv2d conv1;
  nn::BatchNorm2d bn1;
  nn::Conv2d conv2;
  nn::BatchNorm2d bn2;
  nn::Conv2d conv3;
  nn::BatchNorm2d bn3;
  nn::Sequential downsample{nullptr};
};
TORCH_MODULE(Bottleneck);

/// torchvision's _make_layer: the first block takes the stride (and the projection), the rest
/// keep the size. `in` becomes the layer's output channels.
template <typename Block, typename BlockImpl = typename Block::ContainedType>
nn::Sequential makeLayer(int64_t& in, int64_t planes, int64_t blocks, int64_t stride) {
  nn::Sequential layer;
  for (int64_t i = 0; i < blocks; ++i) {
    layer->push_back(Block(in, planes, i == 0 ? stride : 1));
    in = planes * BlockImpl::kExpansion;
  }
  return layer;
}

struct Layout {
  bool bottleneck;
  std::array<int64_t, 4> blocks;
};

Layout layoutFor(int depth) {
  switch (depth) {
    case 18: return {false, {2, 2, 2, 2}};
    case 34: return {false, {3, 4, 6, 3}};
    case 50: return {true, {3, 4, 6, 3}};
    case 101: return {true, {3, 4, 23, 3}};
    default: throw Error("ResNet depth " + std::to_string(depth) + ": expected 18, 34, 50 or 101");
  }
}

}  // namespace

ResNetImpl::ResNetImpl(const BackboneConfig& config) : config_(config) {
  const Layout layout = layoutFor(config.depth);
  if (!(config.width > 0.0) || !std::isfinite(config.width))
    throw Error("ResNet width " + std::to_string(config.width) + ": expected a positive multiplier");
  const auto scaled = [&](int64_t base) { return std::max<int64_t>(8, std::lround(static_cast<double>(base) * config.width)); };

  int64_t in = scaled(64);
  conv1 = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(3, in, 7).stride(2).padding(3).bias(false)));
  bn1 = register_module("bn1", nn::BatchNorm2d(in));
  nn::Sequential* layers[] = {&layer1, &layer2, &layer3, &layer4};
  const int64_t base_widths[] = {64, 128, 256, 512};
  for (size_t s = 0; s < 4; ++s) {
    const int64_t planes = scaled(base_widths[s]), stride = s == 0 ? 1 : 2;
    *layers[s] = register_module("layer" + std::to_string(s + 1),
                                 layout.bottleneck ? makeLayer<Bottleneck>(in, planes, layout.blocks[s], stride)
                                                   : makeLayer<BasicBlock>(in, planes, layout.blocks[s], stride));
    out_channels_.push_back(in);
  }

  for (const auto& m : modules(/*include_self=*/false)) {
    if (auto* conv = m->as<nn::Conv2dImpl>()) {
      nn::init::kaiming_normal_(conv->weight, 0.0, torch::kFanOut, torch::kReLU);
      if (config.channels_last) conv->weight.set_data(conv->weight.contiguous(torch::MemoryFormat::ChannelsLast));
    } else if (auto* bn = m->as<nn::BatchNorm2dImpl>()) {
      nn::init::ones_(bn->weight);
      nn::init::zeros_(bn->bias);
      if (config.frozen_bn) {
        bn->weight.requires_grad_(false);
        bn->bias.requires_grad_(false);
      }
    }
  }
  train(is_training());  // puts frozen BN layers in eval mode from the start
}

void ResNetImpl::train(bool on) {
  if (on && fused_) throw Error("ResNet: its batch norms were folded for inference (fuseBatchNorm), it cannot train");
  nn::Module::train(on);
  if (!config_.frozen_bn) return;
  for (const auto& m : modules(/*include_self=*/false))
    if (auto* bn = m->as<nn::BatchNorm2dImpl>()) bn->eval();
}

void ResNetImpl::fuseBatchNorm() {
  if (fused_) return;
  eval();
  fuseChild(*this, conv1, "conv1", bn1, "bn1");
  for (const nn::Sequential* layer : {&layer1, &layer2, &layer3, &layer4}) {
    for (const auto& block : (*layer)->children()) {
      if (auto* basic = block->as<BasicBlockImpl>()) basic->fuseBatchNorm();
      if (auto* bottleneck = block->as<BottleneckImpl>()) bottleneck->fuseBatchNorm();
    }
  }
  fused_ = true;
}

std::vector<torch::Tensor> ResNetImpl::forward(const torch::Tensor& x) {
  if (x.dim() != 4 || x.size(1) != 3) throw Error("ResNet: expected an image batch [B, 3, H, W], got " + shapeString(x.sizes()));
  const torch::Tensor input = config_.channels_last ? x.contiguous(torch::MemoryFormat::ChannelsLast) : x;
  const torch::Tensor stem = torch::max_pool2d(convBn(conv1, bn1, input).relu_(), 3, 2, 1);
  torch::Tensor c2 = layer1->forward(stem);
  torch::Tensor c3 = layer2->forward(c2);
  torch::Tensor c4 = layer3->forward(c3);
  torch::Tensor c5 = layer4->forward(c4);
  if (!config_.channels_last) return {std::move(c2), std::move(c3), std::move(c4), std::move(c5)};
  // Back to NCHW for the caller: LibTorch 1.13's NHWC BatchNorm / GroupNorm downstream would be
  // slower than these copies (about 1/50 of the backbone's time).
  return {c2.contiguous(), c3.contiguous(), c4.contiguous(), c5.contiguous()};
}

}  // namespace riw::riwnet
