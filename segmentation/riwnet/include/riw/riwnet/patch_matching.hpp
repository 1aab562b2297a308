#pragma once
// Cross-scale non-local patch matching, the core of RiWFPN's progressive top-down interaction
// (PTI, RiWNet section III-A, equations 1-3): every r x r patch of the finer map is compared
// with every r x r patch of the coarser map through embedded-Gaussian affinities, and the
// softmax-weighted patches of the coarser map's values are folded back and added to the finer
// map. Written with conv2d only: the key patches become the weights of a convolution over the
// queries (the scores), and the value patches, flipped, the weights of a second convolution over
// the scores (equal to conv_transpose2d, which oneDNN runs about 5x slower on CPU).
#include <torch/torch.h>

namespace riw::riwnet {

struct PatchMatchingOptions {
  int64_t channels = 64;        // channels of both maps (and of the output)
  int64_t embed_channels = 32;  // channels of the embeddings W_theta, W_f
  int64_t patch = 3;            // r (odd)
  int64_t key_stride = 1;       // keys/values taken from the coarser map subsampled by this
};

class CrossScalePatchMatchingImpl : public torch::nn::Module {
 public:
  explicit CrossScalePatchMatchingImpl(const PatchMatchingOptions& options);
  /// fine [B,C,Hf,Wf], coarse [B,C,Hc,Wc] -> fine + W_z(matched values), [B,C,Hf,Wf].
  torch::Tensor forward(const torch::Tensor& fine, const torch::Tensor& coarse);
  /// The softmax-normalised affinities [B, Nk, Hf, Wf] (Nk = key positions), eq. 2; for tests.
  torch::Tensor affinities(const torch::Tensor& fine, const torch::Tensor& coarse);
  /// The aggregated values before W_z, [B, C, Hf, Wf], eq. 3; for tests.
  torch::Tensor matchedValues(const torch::Tensor& fine, const torch::Tensor& coarse);

  torch::nn::Conv2d theta{nullptr}, phi{nullptr}, g{nullptr}, out{nullptr};

 private:
  torch::Tensor keysOf(const torch::Tensor& coarse) const;
  PatchMatchingOptions options_;
};
TORCH_MODULE(CrossScalePatchMatching);

}  // namespace riw::riwnet
