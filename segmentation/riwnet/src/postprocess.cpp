#include <riw/core/error.hpp>
#include <riw/riwnet/postprocess.hpp>

#include <string>
#include <vector>

namespace riw::riwnet {

namespace {
// The one implementation of SOLOv2 inference. Constant text: every number comes in as an argument.
const char* const kPostprocessSource = R"JIT(
def points_nms(self, heat: Tensor) -> Tensor:
    # Reference points_nms: a cell survives when it equals the max of the 2x2 window that ends at
    # it (itself and its upper, left and upper-left neighbours).
    hmax = torch.max_pool2d(heat.unsqueeze(0), [2, 2], [1, 1], [1, 1])[0]
    keep = (hmax[:, :-1, :-1] == heat).to(heat.dtype)
    return heat * keep

def matrix_nms(self, masks: Tensor, labels: Tensor, scores: Tensor, mask_areas: Tensor, sigma: float) -> Tensor:
    # SOLOv2 Eq. 4, gaussian kernel; masks sorted by score, descending.
    n = scores.size(0)
    if n == 0:
        return scores
    flat = masks.reshape(n, -1).to(scores.dtype)
    inter = torch.mm(flat, flat.t())
    areas = mask_areas.to(scores.dtype).expand(n, n)
    iou = (inter / (areas + areas.t() - inter)).triu(1)
    same_label = (labels.expand(n, n) == labels.expand(n, n).t()).to(scores.dtype).triu(1)
    decay_iou = iou * same_label
    # How much each suppressor was itself suppressed (its max IoU with a higher-scored mask).
    compensate_iou = torch.amax(decay_iou, 0).expand(n, n).t()
    decay = torch.exp(-sigma * decay_iou ** 2) / torch.exp(-sigma * compensate_iou ** 2)
    return scores * torch.amin(decay, 0)

def solo_postprocess(self, category: List[Tensor], kernels: List[Tensor], mask_features: Tensor, batch_index: int,
                     strides: List[int], score_threshold: float, mask_threshold: float, update_threshold: float,
                     nms_sigma: float, nms_pre: int, max_instances: int) -> Tuple[Tensor, Tensor, Tensor]:
    features = mask_features[batch_index]
    e = features.size(0)
    h = features.size(1)
    w = features.size(2)
    level_scores: List[Tensor] = []
    level_kernels: List[Tensor] = []
    level_strides: List[Tensor] = []
    for level in range(len(category)):
        heat = self.points_nms(category[level][batch_index].sigmoid())
        cells = heat.size(1) * heat.size(2)
        level_scores.append(heat.permute(1, 2, 0).reshape(cells, heat.size(0)))
        level_kernels.append(kernels[level][batch_index].permute(1, 2, 0).reshape(cells, e))
        level_strides.append(features.new_full([cells], float(strides[level])))
    cell_scores = torch.cat(level_scores, 0)
    hits = (cell_scores > score_threshold).nonzero()
    empty = (features.new_zeros([0, 4 * h, 4 * w]), features.new_zeros([0]), hits.new_zeros([0]))
    if hits.size(0) == 0:
        return empty
    cell = hits[:, 0]
    labels = hits[:, 1]
    scores = cell_scores[cell, labels]
    # Dynamic 1x1 conv of each candidate's kernel with the mask features.
    soft = torch.mm(torch.cat(level_kernels, 0)[cell], features.reshape(e, h * w)).reshape(-1, h, w).sigmoid()
    binary = soft > mask_threshold
    areas = binary.sum([1, 2]).to(soft.dtype)
    keep = areas > torch.cat(level_strides, 0)[cell]
    if not bool(keep.any()):
        return empty
    soft = soft[keep]
    binary = binary[keep]
    areas = areas[keep]
    labels = labels[keep]
    # Maskness: mean soft value inside the binary mask.
    scores = scores[keep] * (soft * binary.to(soft.dtype)).sum([1, 2]) / areas
    order = torch.argsort(scores, descending=True)[:nms_pre]
    soft = soft[order]
    labels = labels[order]
    scores = self.matrix_nms(binary[order], labels, scores[order], areas[order], nms_sigma)
    keep = scores >= update_threshold
    if not bool(keep.any()):
        return empty
    soft = soft[keep]
    labels = labels[keep]
    scores = scores[keep]
    order = torch.argsort(scores, descending=True)[:max_instances]
    masks = torch.upsample_bilinear2d(soft[order].unsqueeze(0), [4 * h, 4 * w], False)[0]
    return masks, scores[order], labels[order]
)JIT";

torch::jit::Module compilePostprocessModule() {
  torch::jit::Module module("RiwSoloPostprocess");
  module.define(SoloPostprocessor::torchScriptSource());
  module.eval();
  return module;
}

Instances toInstances(const torch::jit::IValue& result) {
  const auto& elements = result.toTupleRef().elements();
  return {elements[0].toTensor(), elements[1].toTensor(), elements[2].toTensor()};
}
}  // namespace

const std::string& SoloPostprocessor::torchScriptSource() {
  static const std::string source(kPostprocessSource);
  return source;
}

SoloPostprocessor::SoloPostprocessor(const HeadConfig& head, const InferenceConfig& inference)
    : head_(head), inference_(inference), module_(compilePostprocessModule()) {
  validateHeadConfig(head_);
  if (inference_.nms_pre <= 0 || inference_.max_instances <= 0) throw Error("SOLOv2 inference: nms_pre and max_instances must be positive");
  if (!(inference_.nms_sigma > 0)) throw Error("SOLOv2 inference: nms_sigma must be positive");
}

Instances SoloPostprocessor::run(const HeadOutput& out, int64_t batch_index) const {
  const size_t levels = head_.grids.size();
  if (out.category.size() != levels || out.kernels.size() != levels || !out.mask_features.defined())
    throw Error("SOLOv2 inference: head output must have " + std::to_string(levels) + " levels and mask features");
  if (batch_index < 0 || batch_index >= out.mask_features.size(0))
    throw Error("SOLOv2 inference: batch index " + std::to_string(batch_index) + " out of range");
  for (size_t l = 0; l < levels; ++l)
    if (out.kernels[l].size(1) != out.mask_features.size(1))
      throw Error("SOLOv2 inference: level " + std::to_string(l) + " kernels and mask features differ in channels");
  torch::NoGradGuard no_grad;
  return toInstances(module_.get_method("solo_postprocess")(
      {out.category, out.kernels, out.mask_features, batch_index, head_.strides, inference_.score_threshold,
       inference_.mask_threshold, inference_.update_threshold, inference_.nms_sigma, inference_.nms_pre,
       inference_.max_instances}));
}

torch::Tensor matrixNms(const torch::Tensor& masks, const torch::Tensor& labels, const torch::Tensor& scores,
                        const torch::Tensor& mask_areas, double sigma) {
  const int64_t n = scores.dim() == 1 ? scores.size(0) : -1;
  if (n < 0 || masks.dim() != 3 || masks.size(0) != n || labels.numel() != n || mask_areas.numel() != n)
    throw Error("matrix NMS: masks [N, h, w], labels, scores and mask areas [N] needed");
  const torch::jit::Module module = compilePostprocessModule();
  return module.get_method("matrix_nms")({masks, labels, scores, mask_areas, sigma}).toTensor();
}

}  // namespace riw::riwnet
