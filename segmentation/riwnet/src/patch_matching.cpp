#include <riw/core/error.hpp>
#include <riw/riwnet/patch_matching.hpp>

#include <cmath>

namespace riw::riwnet {

namespace F = torch::nn::functional;

CrossScalePatchMatchingImpl::CrossScalePatchMatchingImpl(const PatchMatchingOptions& options) : options_(options) {
  if (options.patch < 1 || options.patch % 2 == 0) throw Error("patch matching: patch size must be odd, got " + std::to_string(options.patch));
  if (options.key_stride < 1) throw Error("patch matching: key_stride must be >= 1");
  const int64_t c = options.channels, e = options.embed_channels;
  theta = register_module("theta", torch::nn::Conv2d(torch::nn::Conv2dOptions(c, e, 1)));
  phi = register_module("phi", torch::nn::Conv2d(torch::nn::Conv2dOptions(c, e, 1)));
  g = register_module("g", torch::nn::Conv2d(torch::nn::Conv2dOptions(c, c, 1)));
  out = register_module("out", torch::nn::Conv2d(torch::nn::Conv2dOptions(c, c, 1)));
  // As in non-local networks, W_z starts at zero so the block starts as the identity.
  torch::NoGradGuard no_grad;
  out->weight.zero_();
  out->bias.zero_();
}

torch::Tensor CrossScalePatchMatchingImpl::keysOf(const torch::Tensor& coarse) const {
  if (options_.key_stride == 1) return coarse;
  return F::avg_pool2d(coarse, F::AvgPool2dFuncOptions(options_.key_stride).ceil_mode(true));
}

torch::Tensor CrossScalePatchMatchingImpl::affinities(const torch::Tensor& fine, const torch::Tensor& coarse) {
  const int64_t b = fine.size(0), r = options_.patch, pad = r / 2, e = options_.embed_channels;
  const torch::Tensor query = theta(fine);
  const torch::Tensor key = phi(keysOf(coarse));
  const int64_t num_keys = key.size(2) * key.size(3);
  // Key patches as convolution weights [B*Nk, E, r, r]; one group per image of the batch.
  const torch::Tensor key_patches = F::unfold(key, F::UnfoldFuncOptions(r).padding(pad))  // [B, E*r*r, Nk]
                                        .transpose(1, 2)
                                        .reshape({b * num_keys, e, r, r});
  const torch::Tensor scores =
      F::conv2d(query.reshape({1, b * e, query.size(2), query.size(3)}), key_patches,
                F::Conv2dFuncOptions().padding(pad).groups(b))
          .view({b, num_keys, query.size(2), query.size(3)});
  // Embedded Gaussian (eq. 1) normalised over the coarser map's positions (eq. 2); the
  // 1/sqrt(d) temperature keeps the softmax out of saturation at initialisation.
  return torch::softmax(scores * (1.0 / std::sqrt(static_cast<double>(e * r * r))), 1);
}

torch::Tensor CrossScalePatchMatchingImpl::matchedValues(const torch::Tensor& fine, const torch::Tensor& coarse) {
  const int64_t b = fine.size(0), r = options_.patch, pad = r / 2, c = options_.channels;
  const torch::Tensor weights = affinities(fine, coarse);  // [B, Nk, Hf, Wf]
  const int64_t num_keys = weights.size(1);
  const torch::Tensor value = g(keysOf(coarse));
  // Value patches folded back (eq. 3): conv_transpose2d with the patches as weights, written as
  // conv2d with spatially flipped kernels [B*C, Nk, r, r]; overlapping patches are averaged.
  const torch::Tensor value_patches = F::unfold(value, F::UnfoldFuncOptions(r).padding(pad))  // [B, C*r*r, Nk]
                                          .view({b, c, r, r, num_keys})
                                          .permute({0, 1, 4, 2, 3})
                                          .flip({3, 4})
                                          .reshape({b * c, num_keys, r, r});
  const torch::Tensor folded =
      F::conv2d(weights.reshape({1, b * num_keys, weights.size(2), weights.size(3)}), value_patches,
                F::Conv2dFuncOptions().padding(r - 1 - pad).groups(b));
  return folded.view({b, c, weights.size(2), weights.size(3)}) * (1.0 / static_cast<double>(r * r));
}

torch::Tensor CrossScalePatchMatchingImpl::forward(const torch::Tensor& fine, const torch::Tensor& coarse) {
  return fine + out(matchedValues(fine, coarse));
}

}  // namespace riw::riwnet
