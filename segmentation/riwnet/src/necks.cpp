#include <riw/core/error.hpp>
#include <riw/riwnet/necks.hpp>

#include "neck_layers.hpp"

namespace riw::riwnet {

std::shared_ptr<NeckImpl> makeRiwFpn(const NeckConfig& config, const std::vector<int64_t>& in_channels);  // riwfpn.cpp

namespace {

using detail::conv;
using detail::upsampleTo;
namespace F = torch::nn::functional;

torch::Tensor run(torch::nn::ModuleList& list, size_t i, const torch::Tensor& x) {
  return list[i]->as<torch::nn::Conv2d>()->forward(x);
}

/// FPN, and with bottom_up the PANet neck (PAFPN).
class FpnImpl : public NeckImpl {
 public:
  FpnImpl(const NeckConfig& config, const std::vector<int64_t>& in, bool bottom_up) : bottom_up_(bottom_up) {
    const int64_t c = config.channels;
    const std::vector<int64_t> same(in.size(), c), above(in.size() - 1, c);
    lateral_convs_ = register_module("lateral_convs", detail::convsPerLevel(in, c, 1));
    fpn_convs_ = register_module("fpn_convs", detail::convsPerLevel(same, c, 3));
    if (bottom_up) {
      downsample_convs_ = register_module("downsample_convs", detail::convsPerLevel(above, c, 3, 2));
      pafpn_convs_ = register_module("pafpn_convs", detail::convsPerLevel(above, c, 3));
    }
  }

  std::vector<torch::Tensor> forward(const std::vector<torch::Tensor>& c) override {
    std::vector<torch::Tensor> lateral(c.size());
    for (size_t i = 0; i < c.size(); ++i) lateral[i] = run(lateral_convs_, i, c[i]);
    for (size_t i = c.size() - 1; i > 0; --i) lateral[i - 1] = lateral[i - 1] + upsampleTo(lateral[i], lateral[i - 1]);
    std::vector<torch::Tensor> p(c.size());
    for (size_t i = 0; i < c.size(); ++i) p[i] = run(fpn_convs_, i, lateral[i]);
    if (bottom_up_) p = detail::bottomUp(p, downsample_convs_, pafpn_convs_);
    p.push_back(detail::extraLevel(p.back()));
    return p;
  }

 private:
  bool bottom_up_;
  torch::nn::ModuleList lateral_convs_{nullptr}, fpn_convs_{nullptr}, downsample_convs_{nullptr}, pafpn_convs_{nullptr};
};

/// HRFPN (HRNet, Sun et al. 2019): all levels at C2's resolution, concatenated, reduced by a
/// 1x1 conv, then average-pooled by 1, 2, 4, 8, 16 (ceil, so sizes match the other necks) and smoothed by 3x3 convs.
class HrFpnImpl : public NeckImpl {
 public:
  HrFpnImpl(const NeckConfig& config, const std::vector<int64_t>& in) {
    int64_t total = 0;
    for (int64_t channels : in) total += channels;
    reduction_conv_ = register_module("reduction_conv", conv(total, config.channels, 1));
    fpn_convs_ = register_module("fpn_convs", detail::convsPerLevel(std::vector<int64_t>(5, config.channels), config.channels, 3));
  }

  std::vector<torch::Tensor> forward(const std::vector<torch::Tensor>& c) override {
    std::vector<torch::Tensor> up{c[0]};
    for (size_t i = 1; i < c.size(); ++i)
      up.push_back(F::interpolate(c[i], F::InterpolateFuncOptions()
                                            .size(std::vector<int64_t>{c[0].size(2), c[0].size(3)})
                                            .mode(torch::kBilinear)
                                            .align_corners(false)));
    const torch::Tensor reduced = reduction_conv_(torch::cat(up, 1));
    std::vector<torch::Tensor> p;
    for (int64_t i = 0; i < 5; ++i) {
      const int64_t k = int64_t{1} << i;
      const torch::Tensor level = i == 0 ? reduced : F::avg_pool2d(reduced, F::AvgPool2dFuncOptions(k).stride(k).ceil_mode(true));
      p.push_back(run(fpn_convs_, static_cast<size_t>(i), level));
    }
    return p;
  }

 private:
  torch::nn::Conv2d reduction_conv_{nullptr};
  torch::nn::ModuleList fpn_convs_{nullptr};
};

}  // namespace

const std::vector<std::string>& neckNames() {
  static const std::vector<std::string> names{"fpn", "pafpn", "hrfpn", "riwfpn"};
  return names;
}

std::shared_ptr<NeckImpl> makeNeck(const NeckConfig& config, const std::vector<int64_t>& in_channels) {
  if (in_channels.size() != 4) throw Error("neck: expected the channels of C2..C5 (4 levels)");
  if (config.channels < 1) throw Error("neck: channels must be positive");
  if (config.type == "fpn") return std::make_shared<FpnImpl>(config, in_channels, false);
  if (config.type == "pafpn") return std::make_shared<FpnImpl>(config, in_channels, true);
  if (config.type == "hrfpn") return std::make_shared<HrFpnImpl>(config, in_channels);
  if (config.type == "riwfpn") return makeRiwFpn(config, in_channels);
  throw Error("unknown neck '" + config.type + "' (known: fpn, pafpn, hrfpn, riwfpn)");
}

}  // namespace riw::riwnet
