#pragma once
// Feature pyramid necks, chosen by name: C2..C5 of the backbone -> P2..P6 (strides 4..64), all
// with `channels` channels.
//   fpn    : FPN (Lin et al. 2017), lateral 1x1 + nearest top-down sum + 3x3 outputs, P6 by max-pool.
//   pafpn  : PANet (Liu et al. 2018): FPN plus bottom-up path augmentation.
//   hrfpn  : HRNet's HRFPN: every level upsampled to C2, concatenated, reduced, average-pooled.
//   riwfpn : RiWNet's RiWFPN (section III-A): progressive top-down interaction (PTI: cross-scale
//            non-local patch matching C5->C4->C3, then progressive concatenation), attention
//            refinement (ARM: CBAM on C5 and on the three concatenations, FcaNet on C2) and
//            bottom-up path augmentation (BPA). Each of the three can be switched off (Table 1).
// Module names follow mmdetection's necks so their layouts read the same.
#include <riw/riwnet/patch_matching.hpp>

#include <torch/torch.h>

#include <memory>
#include <string>
#include <vector>

namespace riw::riwnet {

struct NeckConfig {
  std::string type = "riwfpn";  // fpn | pafpn | hrfpn | riwfpn
  int64_t channels = 64;
  // riwfpn only:
  bool pti = true, arm = true, bpa = true;
  int64_t pti_patch = 3;                // r of the patch matching
  int64_t pti_embed_channels = 32;      // channels of W_theta, W_f
  int64_t pti_key_stride_c5 = 1;        // C5 -> C4 block: keys from C5 as is
  int64_t pti_key_stride_c4 = 2;        // C4 -> C3 block: keys from the C4 result subsampled 2x
  int64_t fca_height = 0, fca_width = 0;  // FcaNet DCT grid on C2 (0: the C2 size at the model's input size)
};

/// The interface of every neck. forward(C2..C5) -> P2..P6.
class NeckImpl : public torch::nn::Module {
 public:
  virtual std::vector<torch::Tensor> forward(const std::vector<torch::Tensor>& c) = 0;
};

/// Builds the neck named by config.type; in_channels are C2..C5's. Unknown name -> riw::Error.
std::shared_ptr<NeckImpl> makeNeck(const NeckConfig& config, const std::vector<int64_t>& in_channels);

/// The neck names makeNeck knows.
const std::vector<std::string>& neckNames();

}  // namespace riw::riwnet
