#pragma once
// The `torchscript` segmenter: runs any TorchScript module that follows this contract, so users
// can bring a model trained in PyTorch (torch.jit.script / torch.jit.trace, then .save()).
//
// Input : forward(image_t, image_t1), each a float32 tensor [1, 3, H, W], RGB, values in [0, 1]
//         (H, W the camera image size, or --option input_height/input_width when the model
//         needs a fixed size: images are resized and the masks resized back).
// Output: a tuple (masks, scores): masks float32 [N, h, w] with per-pixel probabilities in
//         [0, 1] (any h, w: bilinearly resized to H x W), scores float32 [N] in [0, 1].
// Instances with score >= score_threshold become ids 1..N in descending score order; a pixel
// takes the id of the highest-scoring instance whose probability >= mask_threshold.
#include <riw/segmentation/motion_segmenter.hpp>

#include <memory>
#include <string>

namespace riw::riwnet {

struct TorchScriptSegmenterConfig {
  std::string model_path;        // option "model"
  float score_threshold = 0.3f;  // option "score_threshold"
  float mask_threshold = 0.5f;   // option "mask_threshold"
  int input_width = 0, input_height = 0;  // 0 = native image size
  int num_threads = 2;           // Debian's LibTorch uses one thread unless told
};

/// Parses SegmenterOptions into the config; throws riw::Error on bad values.
TorchScriptSegmenterConfig torchScriptConfigFromOptions(const SegmenterOptions& options);

class TorchScriptSegmenter final : public MotionSegmenter {
 public:
  /// Loads the module; a missing or invalid file throws riw::Error naming it.
  explicit TorchScriptSegmenter(const TorchScriptSegmenterConfig& config);
  ~TorchScriptSegmenter() override;
  std::string name() const override { return "torchscript"; }
  InstanceMasks segment(const cv::Mat& image_t, const cv::Mat& image_t1, const SegmentationContext& ctx) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  TorchScriptSegmenterConfig config_;
};

/// Adds the LibTorch segmenters ("torchscript", "riwnet") to a registry.
void registerSegmenters(SegmenterRegistry& registry);

}  // namespace riw::riwnet
