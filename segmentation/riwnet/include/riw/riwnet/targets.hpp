#pragma once
// SOLOv2 training targets (reference solov2_target_single; SOLO paper Sec. 3.3.1): an instance
// goes to every level whose scale range holds sqrt(box w * box h); on a level, the grid cells
// of its centre region (centre of mass +- 0.5 * sigma * box size, at most one cell around the
// centre cell) are positive, labelled with its class and trained on its mask.
#include <riw/riwnet/head.hpp>

#include <torch/torch.h>

#include <cstdint>
#include <vector>

namespace riw::riwnet {

struct GroundTruth {
  torch::Tensor masks;   // [N, H, W] uint8/bool (non-zero = inside) at padded input size
  torch::Tensor labels;  // [N] int64 in 0..num_classes-1
};

struct LevelTargets {
  torch::Tensor category;        // [S, S] int64: class index, or num_classes for background
  torch::Tensor positive;        // [S*S] bool
  torch::Tensor masks;           // [num_pos, H/4, W/4] float 0/1 target masks of the positive cells, by ascending cell index
  torch::Tensor positive_index;  // [num_pos] int64 cell indices (i*S+j), ascending
};

/// Targets of one image for every level. feature_height/width = mask feature size (H/4, W/4);
/// the masks must be exactly 4x that size. Box = the mask's pixel extent (w = x_max - x_min + 1),
/// centre = centre of mass in pixel-index coordinates; empty masks are skipped. Where the
/// centre regions of two instances share a cell, the later instance owns it (category and
/// mask; the reference also overwrites the category, but keeps both masks). Target masks at 1/4
/// are the reference's rescale (bilinear, half-pixel centres, = cv2 INTER_LINEAR in
/// mmcv.imrescale) thresholded at >= 0.5. Throws riw::Error on bad shapes or labels.
std::vector<LevelTargets> assignTargets(const GroundTruth& gt, const HeadConfig& config, int64_t feature_height, int64_t feature_width);

/// The 1/4 target-mask rescale alone: [N, H, W] (any dtype) -> [N, H/4, W/4] float 0/1.
torch::Tensor downscaleTargetMasks(const torch::Tensor& masks, int64_t feature_height, int64_t feature_width);

}  // namespace riw::riwnet
