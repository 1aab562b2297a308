// RiWFPN (RiWNet section III-A, Fig. 3): PTI, ARM and BPA, each switchable for the ablation.
#include <riw/riwnet/attention.hpp>
#include <riw/riwnet/necks.hpp>

#include "neck_layers.hpp"

namespace riw::riwnet {

namespace {

using detail::upsampleTo;

class RiwFpnImpl : public NeckImpl {
 public:
  RiwFpnImpl(const NeckConfig& config, const std::vector<int64_t>& in) : config_(config) {
    const int64_t c = config.channels;
    lateral_convs_ = register_module("lateral_convs", detail::convsPerLevel(in, c, 1));
    fpn_convs_ = register_module("fpn_convs", detail::convsPerLevel({c, c, c, c}, c, 3));
    // Progressive concatenation: [C_i, up(T_(i+1))] -> 1x1 -> T_i for C4, C3, C2.
    fuse_convs_ = register_module("fuse_convs", detail::convsPerLevel({2 * c, 2 * c, 2 * c}, c, 1));
    if (config.pti) {
      pti_ = register_module("pti", torch::nn::ModuleList());
      for (int64_t stride : {config.pti_key_stride_c5, config.pti_key_stride_c4}) {
        PatchMatchingOptions o;
        o.channels = c;
        o.embed_channels = config.pti_embed_channels;
        o.patch = config.pti_patch;
        o.key_stride = stride;
        pti_->push_back(CrossScalePatchMatching(o));
      }
    }
    if (config.arm) {
      // cbam.0 on C5, cbam.1..3 on the concatenations at C4, C3, C2; FcaNet on C2.
      cbam_ = register_module("cbam", torch::nn::ModuleList());
      cbam_->push_back(CBAM(c));
      for (int i = 0; i < 3; ++i) cbam_->push_back(CBAM(2 * c));
      const int64_t fh = config.fca_height > 0 ? config.fca_height : 56;
      const int64_t fw = config.fca_width > 0 ? config.fca_width : 56;
      fca_ = register_module("fca", MultiSpectralAttention(c, fh, fw));
    }
    if (config.bpa) {
      downsample_convs_ = register_module("downsample_convs", detail::convsPerLevel({c, c, c}, c, 3, 2));
      pafpn_convs_ = register_module("pafpn_convs", detail::convsPerLevel({c, c, c}, c, 3));
    }
  }

  std::vector<torch::Tensor> forward(const std::vector<torch::Tensor>& c) override {
    std::vector<torch::Tensor> lateral(4);
    for (size_t i = 0; i < 4; ++i) lateral[i] = lateral_convs_[i]->as<torch::nn::Conv2d>()->forward(c[i]);
    if (config_.arm) {
      lateral[0] = fca_(lateral[0]);
      lateral[3] = cbam_[0]->as<CBAM>()->forward(lateral[3]);
    }
    // PTI, step 1: cross-scale patch matching C5 -> C4, then that result -> C3 (none into C2).
    std::vector<torch::Tensor> matched = lateral;
    if (config_.pti) {
      matched[2] = pti_[0]->as<CrossScalePatchMatching>()->forward(lateral[2], lateral[3]);
      matched[1] = pti_[1]->as<CrossScalePatchMatching>()->forward(lateral[1], matched[2]);
    }
    // PTI, step 2: progressive top-down concatenation, refined by CBAM when ARM is on.
    std::vector<torch::Tensor> top_down(4);
    top_down[3] = matched[3];
    for (int i = 2; i >= 0; --i) {
      torch::Tensor joined = torch::cat({matched[i], upsampleTo(top_down[i + 1], matched[i])}, 1);
      if (config_.arm) joined = cbam_[static_cast<size_t>(3 - i)]->as<CBAM>()->forward(joined);
      top_down[i] = fuse_convs_[static_cast<size_t>(2 - i)]->as<torch::nn::Conv2d>()->forward(joined);
    }
    std::vector<torch::Tensor> p(4);
    for (size_t i = 0; i < 4; ++i) p[i] = fpn_convs_[i]->as<torch::nn::Conv2d>()->forward(top_down[i]);
    if (config_.bpa) p = detail::bottomUp(p, downsample_convs_, pafpn_convs_);
    p.push_back(detail::extraLevel(p.back()));
    return p;
  }

 private:
  NeckConfig config_;
  torch::nn::ModuleList lateral_convs_{nullptr}, fpn_convs_{nullptr}, fuse_convs_{nullptr}, pti_{nullptr}, cbam_{nullptr},
      downsample_convs_{nullptr}, pafpn_convs_{nullptr};
  MultiSpectralAttention fca_{nullptr};
};

}  // namespace

std::shared_ptr<NeckImpl> makeRiwFpn(const NeckConfig& config, const std::vector<int64_t>& in_channels) {
  return std::make_shared<RiwFpnImpl>(config, in_channels);
}

}  // namespace riw::riwnet
