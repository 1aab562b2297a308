#include <riw/core/error.hpp>
#include <riw/riwnet/riwnet.hpp>
#include <riw/riwnet/torchscript_segmenter.hpp>

#include "image_tensor.hpp"

#include <opencv2/imgproc.hpp>
#include <ATen/Parallel.h>
#include <torch/script.h>

#include <algorithm>
#include <filesystem>
#include <numeric>

namespace riw::riwnet {

namespace {
float parseFloat(const SegmenterOptions& o, const std::string& key, float fallback) {
  const auto it = o.find(key);
  if (it == o.end()) return fallback;
  try {
    return std::stof(it->second);
  } catch (const std::exception&) {
    throw Error("segmenter option '" + key + "': not a number: '" + it->second + "'");
  }
}

}  // namespace

TorchScriptSegmenterConfig torchScriptConfigFromOptions(const SegmenterOptions& o) {
  TorchScriptSegmenterConfig c;
  const auto it = o.find("model");
  if (it == o.end() || it->second.empty()) throw Error("torchscript segmenter needs a model: --segmenter-option model=FILE.pt");
  c.model_path = it->second;
  c.score_threshold = parseFloat(o, "score_threshold", c.score_threshold);
  c.mask_threshold = parseFloat(o, "mask_threshold", c.mask_threshold);
  c.input_width = static_cast<int>(parseFloat(o, "input_width", 0));
  c.input_height = static_cast<int>(parseFloat(o, "input_height", 0));
  c.num_threads = static_cast<int>(parseFloat(o, "threads", static_cast<float>(c.num_threads)));
  return c;
}

struct TorchScriptSegmenter::Impl {
  torch::jit::script::Module module;
};

TorchScriptSegmenter::TorchScriptSegmenter(const TorchScriptSegmenterConfig& config)
    : impl_(std::make_unique<Impl>()), config_(config) {
  if (!std::filesystem::exists(config.model_path)) throwFileError(config.model_path, 0, "model file not found");
  try {
    impl_->module = torch::jit::load(config.model_path, torch::kCPU);
  } catch (const c10::Error&) {
    throwFileError(config.model_path, 0, "not a TorchScript module (torch::jit::load failed)");
  }
  impl_->module.eval();
  if (config.num_threads > 0) at::set_num_threads(config.num_threads);
}

TorchScriptSegmenter::~TorchScriptSegmenter() = default;

InstanceMasks TorchScriptSegmenter::segment(const cv::Mat& image_t, const cv::Mat& image_t1, const SegmentationContext&) {
  const int H = image_t.rows, W = image_t.cols;
  InstanceMasks result;
  result.ids = cv::Mat::zeros(H, W, CV_16UC1);
  torch::NoGradGuard no_grad;
  const torch::Tensor a = detail::rgbTensor(image_t, config_.input_width, config_.input_height);
  const torch::Tensor b = detail::rgbTensor(image_t1.empty() ? image_t : image_t1, config_.input_width, config_.input_height);
  torch::jit::IValue out;
  try {
    out = impl_->module.forward({a, b});
  } catch (const std::exception& e) {
    std::string msg = e.what();
    msg = msg.substr(0, msg.find('\n'));
    throwFileError(config_.model_path, 0, "forward(image_t, image_t1) failed: " + msg);
  }
  if (!out.isTuple() || out.toTuple()->elements().size() < 2)
    throwFileError(config_.model_path, 0, "forward must return a tuple (masks [N,h,w], scores [N])");
  torch::Tensor masks = out.toTuple()->elements()[0].toTensor().to(torch::kFloat32);
  torch::Tensor scores = out.toTuple()->elements()[1].toTensor().to(torch::kFloat32).flatten();
  if (masks.dim() == 4 && masks.size(0) == 1) masks = masks.squeeze(0);
  if (masks.dim() != 3 || masks.size(0) != scores.size(0))
    throwFileError(config_.model_path, 0, "masks must be [N,h,w] with N = len(scores)");
  const int64_t n = scores.size(0);
  if (n == 0) return result;
  if (masks.size(1) != H || masks.size(2) != W)
    masks = at::upsample_bilinear2d(masks.unsqueeze(0), {H, W}, /*align_corners=*/false).squeeze(0);
  return paintInstances(masks >= config_.mask_threshold, scores, config_.score_threshold);
}

}  // namespace riw::riwnet
