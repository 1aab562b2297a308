#pragma once
// SOLOv2 inference (reference get_seg_single; paper Sec. 4.2): category scores with 2x2 peak
// keep, score threshold, dynamic masks of the kept cells, small-mask removal, maskness
// re-scoring, Matrix NMS (paper Sec. 3.4), top-k, and a x4 bilinear upsample of the kept soft
// masks. The whole pipeline exists once, as TorchScript source (torchScriptSource()), so that
// the exported TorchScript model runs exactly the code that SoloPostprocessor runs here.
#include <riw/riwnet/head.hpp>

#include <torch/script.h>
#include <torch/torch.h>

#include <cstdint>
#include <string>

namespace riw::riwnet {

struct InferenceConfig {
  double score_threshold = 0.1;    // category score (after sigmoid and peak keep)
  double mask_threshold = 0.5;     // soft mask -> binary mask
  double update_threshold = 0.05;  // score after Matrix NMS
  double nms_sigma = 2.0;          // gaussian Matrix NMS kernel
  int64_t nms_pre = 500;           // candidates entering Matrix NMS
  int64_t max_instances = 100;
};

struct Instances {
  torch::Tensor masks;   // [N, h, w] float soft masks (sigmoid) at padded input size = 4x mask feature size
  torch::Tensor scores;  // [N] float, descending
  torch::Tensor labels;  // [N] int64
};

class SoloPostprocessor {
 public:
  /// Compiles torchScriptSource() into a private module; throws riw::Error on a bad config.
  SoloPostprocessor(const HeadConfig& head, const InferenceConfig& inference);
  /// Instances of image batch_index of a head output (no gradients).
  Instances run(const HeadOutput& out, int64_t batch_index = 0) const;

  /// TorchScript source of the post-processing as module methods, for `module.define(source)`:
  ///   solo_postprocess(self, category: List[Tensor], kernels: List[Tensor], mask_features: Tensor,
  ///                    batch_index: int, strides: List[int], score_threshold: float,
  ///                    mask_threshold: float, update_threshold: float, nms_sigma: float,
  ///                    nms_pre: int, max_instances: int) -> Tuple[Tensor, Tensor, Tensor]
  ///       (masks, scores, labels) as in Instances; inputs as in HeadOutput (logits).
  ///   matrix_nms(self, masks, labels, scores, mask_areas, sigma: float) -> Tensor
  ///   points_nms(self, heat: Tensor) -> Tensor   ([C, S, S] probabilities)
  static const std::string& torchScriptSource();

 private:
  HeadConfig head_;
  InferenceConfig inference_;
  torch::jit::Module module_;
};

/// Matrix NMS with the gaussian kernel (paper Eq. 4, reference matrix_nms): masks [N, h, w]
/// bool/float binary, sorted by score descending; labels [N]; scores [N]; mask_areas [N] > 0
/// (pixel counts). Returns the decayed scores [N]. Runs the script's matrix_nms.
torch::Tensor matrixNms(const torch::Tensor& masks, const torch::Tensor& labels, const torch::Tensor& scores,
                        const torch::Tensor& mask_areas, double sigma = 2.0);

}  // namespace riw::riwnet
