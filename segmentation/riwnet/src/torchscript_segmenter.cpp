#include <riw/core/error.hpp>
#include <riw/riwnet/torchscript_segmenter.hpp>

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

/// BGR uint8 image -> [1, 3, H, W] float RGB in [0, 1].
torch::Tensor toTensor(const cv::Mat& bgr, int width, int height) {
  cv::Mat rgb;
  cv::Mat src = bgr;
  if (src.channels() == 1) cv::cvtColor(src, src, cv::COLOR_GRAY2BGR);
  if (width > 0 && height > 0 && (src.cols != width || src.rows != height)) cv::resize(src, src, {width, height});
  cv::cvtColor(src, rgb, cv::COLOR_BGR2RGB);
  rgb.convertTo(rgb, CV_32FC3, 1.0 / 255.0);
  const torch::Tensor t = torch::from_blob(rgb.data, {1, rgb.rows, rgb.cols, 3}, torch::kFloat32);
  return t.permute({0, 3, 1, 2}).contiguous().clone();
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
  const torch::Tensor a = toTensor(image_t, config_.input_width, config_.input_height);
  const torch::Tensor b = toTensor(image_t1.empty() ? image_t : image_t1, config_.input_width, config_.input_height);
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
  masks = masks.contiguous();
  std::vector<int64_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  const float* s = scores.data_ptr<float>();
  std::stable_sort(order.begin(), order.end(), [&](int64_t i, int64_t j) { return s[i] > s[j]; });
  uint16_t next_id = 1;
  // Paint lowest score first so the highest-scoring instance wins overlapping pixels.
  std::vector<std::pair<int64_t, uint16_t>> kept;
  for (int64_t k : order)
    if (s[k] >= config_.score_threshold) kept.emplace_back(k, next_id++);
  for (auto it = kept.rbegin(); it != kept.rend(); ++it) {
    const float* m = masks[it->first].data_ptr<float>();
    bool any = false;
    for (int y = 0; y < H; ++y) {
      uint16_t* row = result.ids.ptr<uint16_t>(y);
      for (int x = 0; x < W; ++x)
        if (m[static_cast<size_t>(y) * W + x] >= config_.mask_threshold) {
          row[x] = it->second;
          any = true;
        }
    }
    if (any) result.scores[it->second] = s[it->first];
  }
  return result;
}

void registerSegmenters(SegmenterRegistry& registry) {
  registry.add("torchscript", [](const SegmenterOptions& o) {
    return std::make_unique<TorchScriptSegmenter>(torchScriptConfigFromOptions(o));
  });
}

}  // namespace riw::riwnet
