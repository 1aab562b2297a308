#pragma once
// SOLOv2 losses (paper Sec. 3.3.2): L = L_cate + lambda * L_mask, focal loss on the category
// grids and dice loss (lambda = 3) on the masks of the positive cells.
#include <riw/riwnet/head.hpp>
#include <riw/riwnet/targets.hpp>

#include <torch/torch.h>

#include <cstdint>
#include <vector>

namespace riw::riwnet {

/// Sigmoid focal loss (Lin et al. 2017, Eq. 5) summed over all cells and classes, divided by
/// avg_factor (num positives + 1 in SOLO). logits [M, C]; targets [M] int64 with C = background.
torch::Tensor focalLoss(const torch::Tensor& logits, const torch::Tensor& targets, double avg_factor,
                        double gamma = 2.0, double alpha = 0.25);

/// Dice loss per instance on sigmoid masks: 1 - 2 sum(p t) / (sum p^2 + 0.001 + sum t^2 + 0.001)
/// (reference dice_loss smoothing). mask_logits and targets [N, h, w]; returns [N].
torch::Tensor diceLoss(const torch::Tensor& mask_logits, const torch::Tensor& targets);

struct LossTerms {
  torch::Tensor total, category, mask;
  int64_t num_positive = 0;
};

/// Full SOLOv2 loss for a batch: targets[b] = assignTargets(...) of image b. Each positive cell's
/// kernel is applied as a 1x1 conv to its image's mask features; mask = dice_weight * mean dice
/// over all positives (0 when there are none), category = focal loss with avg_factor
/// num_positive + 1 (focal_gamma, focal_alpha); total = category + mask. Throws riw::Error when
/// targets and output disagree.
LossTerms soloLoss(const HeadOutput& out, const std::vector<std::vector<LevelTargets>>& targets, const HeadConfig& config,
                   double dice_weight = 3.0, double focal_gamma = 2.0, double focal_alpha = 0.25);

/// Mask logits of the given cells: kernels [E, S, S] (one image, one level), cells [P] int64,
/// features [E, h, w] -> [P, h, w] (the dynamic 1x1 conv, paper Eq. 2).
torch::Tensor dynamicMasks(const torch::Tensor& kernels, const torch::Tensor& cells, const torch::Tensor& features);

}  // namespace riw::riwnet
