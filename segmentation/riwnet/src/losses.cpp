#include <riw/core/error.hpp>
#include <riw/riwnet/losses.hpp>

#include <string>

namespace riw::riwnet {

torch::Tensor focalLoss(const torch::Tensor& logits, const torch::Tensor& targets, double avg_factor, double gamma, double alpha) {
  if (logits.dim() != 2 || targets.dim() != 1 || logits.size(0) != targets.size(0))
    throw Error("focal loss: logits must be [M, C] and targets [M]");
  if (!(avg_factor > 0)) throw Error("focal loss: avg_factor must be positive");
  const int64_t classes = logits.size(1);
  const torch::Tensor labels = targets.to(logits.device(), torch::kInt64);
  if (labels.numel() > 0 && (labels.min().item<int64_t>() < 0 || labels.max().item<int64_t>() > classes))
    throw Error("focal loss: targets must lie in 0.." + std::to_string(classes) + " (" + std::to_string(classes) + " = background)");
  // One-hot over the foreground classes: the background column is dropped.
  const torch::Tensor onehot = torch::one_hot(labels, classes + 1).slice(1, 0, classes).to(logits.dtype());
  const torch::Tensor p = logits.sigmoid();
  const torch::Tensor p_t = p * onehot + (1 - p) * (1 - onehot);  // probability of the true answer
  const torch::Tensor alpha_t = alpha * onehot + (1 - alpha) * (1 - onehot);
  const torch::Tensor ce = torch::binary_cross_entropy_with_logits(logits, onehot, {}, {}, at::Reduction::None);
  return (alpha_t * (1 - p_t).pow(gamma) * ce).sum() / avg_factor;
}

torch::Tensor diceLoss(const torch::Tensor& mask_logits, const torch::Tensor& targets) {
  if (mask_logits.dim() != 3 || mask_logits.sizes() != targets.sizes())
    throw Error("dice loss: mask logits and targets must both be [N, h, w]");
  const torch::Tensor p = mask_logits.sigmoid().flatten(1);
  const torch::Tensor t = targets.to(p.dtype()).flatten(1);
  const torch::Tensor overlap = (p * t).sum(1);
  const torch::Tensor denominator = (p * p).sum(1) + 0.001 + (t * t).sum(1) + 0.001;
  return 1 - 2 * overlap / denominator;
}

torch::Tensor dynamicMasks(const torch::Tensor& kernels, const torch::Tensor& cells, const torch::Tensor& features) {
  const int64_t e = features.size(0);
  const torch::Tensor k = kernels.reshape({e, -1}).index_select(1, cells).t();  // [P, E]
  return k.mm(features.reshape({e, -1})).view({-1, features.size(1), features.size(2)});
}

LossTerms soloLoss(const HeadOutput& out, const std::vector<std::vector<LevelTargets>>& targets, const HeadConfig& config,
                   double dice_weight,
                   double focal_gamma, double focal_alpha) {
  const size_t levels = config.grids.size();
  if (out.category.size() != levels || out.kernels.size() != levels || !out.mask_features.defined())
    throw Error("SOLOv2 loss: head output must have " + std::to_string(levels) + " levels and mask features");
  const int64_t batch = out.mask_features.size(0);
  if (static_cast<int64_t>(targets.size()) != batch) throw Error("SOLOv2 loss: one target list per image needed");
  const auto device = out.mask_features.device();

  std::vector<torch::Tensor> cate_logits, cate_labels, dice;
  int64_t positives = 0;
  for (int64_t b = 0; b < batch; ++b) {
    if (targets[b].size() != levels) throw Error("SOLOv2 loss: image " + std::to_string(b) + " needs targets for every level");
    const torch::Tensor features = out.mask_features[b];
    for (size_t l = 0; l < levels; ++l) {
      const LevelTargets& t = targets[b][l];
      const int64_t grid = config.grids[l];
      if (t.category.numel() != grid * grid || out.category[l].size(2) != grid)
        throw Error("SOLOv2 loss: level " + std::to_string(l) + " grid size differs between targets, output and config");
      cate_logits.push_back(out.category[l][b].permute({1, 2, 0}).reshape({-1, config.num_classes}));
      cate_labels.push_back(t.category.reshape({-1}).to(device));
      const int64_t p = t.positive_index.numel();
      if (p == 0) continue;
      if (t.masks.size(0) != p || t.masks.size(1) != features.size(1) || t.masks.size(2) != features.size(2))
        throw Error("SOLOv2 loss: level " + std::to_string(l) + " target masks must be [num_pos, h, w] at mask feature size");
      positives += p;
      dice.push_back(diceLoss(dynamicMasks(out.kernels[l][b], t.positive_index.to(device), features), t.masks.to(device)));
    }
  }
  LossTerms terms;
  terms.num_positive = positives;
  terms.category = focalLoss(torch::cat(cate_logits), torch::cat(cate_labels), static_cast<double>(positives + 1), focal_gamma,
                             focal_alpha);
  if (dice.empty()) {
    // No positives: a zero that still reaches the mask features and kernels, so every
    // parameter gets a (zero) gradient.
    terms.mask = out.mask_features.sum() * 0.0;
    for (const auto& k : out.kernels) terms.mask = terms.mask + k.sum() * 0.0;
  } else {
    terms.mask = torch::cat(dice).mean() * dice_weight;
  }
  terms.total = terms.category + terms.mask;
  return terms;
}

}  // namespace riw::riwnet
