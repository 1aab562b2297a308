#pragma once
// Small helpers shared by the necks (private to riw::riwnet).
#include <torch/torch.h>

#include <vector>

namespace riw::riwnet::detail {

/// Conv k x k, "same" padding, with bias (mmdetection's necks use no norm).
inline torch::nn::Conv2d conv(int64_t in, int64_t out, int64_t k, int64_t stride = 1) {
  torch::nn::Conv2d c(torch::nn::Conv2dOptions(in, out, k).stride(stride).padding(k / 2));
  torch::nn::init::xavier_uniform_(c->weight);  // mmdetection's FPN init
  torch::nn::init::zeros_(c->bias);
  return c;
}

/// One conv per input level: `in[i]` -> `out` channels, k x k (FPN's laterals: k = 1).
inline torch::nn::ModuleList convsPerLevel(const std::vector<int64_t>& in, int64_t out, int64_t k, int64_t stride = 1) {
  torch::nn::ModuleList list;
  for (int64_t channels : in) list->push_back(conv(channels, out, k, stride));
  return list;
}

/// Nearest upsampling of x to the spatial size of `like` (sizes need not be exact multiples).
inline torch::Tensor upsampleTo(const torch::Tensor& x, const torch::Tensor& like) {
  namespace F = torch::nn::functional;
  return F::interpolate(x, F::InterpolateFuncOptions()
                               .size(std::vector<int64_t>{like.size(2), like.size(3)})
                               .mode(torch::kNearest));
}

/// P6 as mmdetection's FPN makes it for num_outs = 5: max-pool, kernel 1, stride 2.
inline torch::Tensor extraLevel(const torch::Tensor& p5) {
  namespace F = torch::nn::functional;
  return F::max_pool2d(p5, F::MaxPool2dFuncOptions(1).stride(2));
}

/// PANet's bottom-up path: N2 = P2, N(i+1) = pafpn_conv(P(i+1) + downsample_conv(N(i))).
inline std::vector<torch::Tensor> bottomUp(const std::vector<torch::Tensor>& p, torch::nn::ModuleList& downsample,
                                           torch::nn::ModuleList& smooth) {
  std::vector<torch::Tensor> n{p[0]};
  for (size_t i = 0; i + 1 < p.size(); ++i) {
    const torch::Tensor merged = p[i + 1] + downsample[i]->as<torch::nn::Conv2d>()->forward(n[i]);
    n.push_back(smooth[i]->as<torch::nn::Conv2d>()->forward(merged));
  }
  return n;
}

}  // namespace riw::riwnet::detail
