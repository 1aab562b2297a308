#include <riw/core/error.hpp>
#include <riw/riwnet/model_io.hpp>
#include <riw/riwnet/riwnet_segmenter.hpp>
#include <riw/riwnet/runtime.hpp>

#include <algorithm>
#include <cstring>
#include <filesystem>

#include "image_tensor.hpp"
#include "segmenter_options.hpp"

namespace riw::riwnet {

namespace {
bool sameImage(const cv::Mat& a, const cv::Mat& b) {
  if (a.empty() || b.empty() || a.size() != b.size() || a.type() != b.type()) return false;
  for (int y = 0; y < a.rows; ++y)
    if (std::memcmp(a.ptr(y), b.ptr(y), a.cols * a.elemSize()) != 0) return false;
  return true;
}
}  // namespace

std::string defaultModelPath() { return RIW_RIWNET_DEFAULT_MODEL; }

RiWNetSegmenterConfig riwnetConfigFromOptions(const SegmenterOptions& o) {
  detail::rejectUnknownOptions(o, {"model", "score_threshold", "mask_threshold", "threads", "lidar_refine", "static_check"},
                               "riwnet");
  RiWNetSegmenterConfig c;
  if (o.count("model")) c.model = o.at("model");
  c.score_threshold = detail::optionNumber(o, "score_threshold", c.score_threshold);
  c.mask_threshold = detail::optionNumber(o, "mask_threshold", c.mask_threshold);
  c.threads = static_cast<int>(detail::optionNumber(o, "threads", c.threads));
  if (!(c.score_threshold >= 0 && c.score_threshold <= 1)) throw Error("riwnet segmenter: score_threshold must be in [0, 1]");
  if (!(c.mask_threshold > 0 && c.mask_threshold < 1)) throw Error("riwnet segmenter: mask_threshold must be in (0, 1)");
  const double refine = detail::optionNumber(o, "lidar_refine", c.lidar_refine ? 1 : 0);
  if (refine != 0 && refine != 1) throw Error("riwnet segmenter: lidar_refine must be 0 or 1");
  c.lidar_refine = refine == 1;
  const double check = detail::optionNumber(o, "static_check", c.static_check ? 1 : 0);
  if (check != 0 && check != 1) throw Error("riwnet segmenter: static_check must be 0 or 1");
  c.static_check = check == 1;
  if (c.threads < 0) throw Error("riwnet segmenter: threads must be >= 0");
  return c;
}

RiWNetSegmenter::RiWNetSegmenter(const RiWNetSegmenterConfig& config) : config_(config) {
  const std::string path = config.model == "default" ? defaultModelPath() : config.model;
  if (config.model == "default" && !std::filesystem::exists(path))
    throwFileError(path, 0, "the shipped RiWNet model is missing (train one with `riwslam train`, or pass model=FILE)");
  model_ = loadModel(path);
  InferenceConfig inference = model_->config().inference;
  inference.mask_threshold = config.mask_threshold;
  // Only instances scoring at least score_threshold after Matrix NMS are painted, so the rest
  // need not be upsampled to the image (up to max_instances masks of 375x1242: half of predict's
  // time on a jam frame). A final score is at most its category score (maskness and decay are
  // <= 1), and a candidate only decays lower-scored ones, so candidates below the threshold can
  // go before the dynamic convolution and Matrix NMS too: the painted instances are the same.
  inference.update_threshold = std::max(inference.update_threshold, config.score_threshold);
  inference.score_threshold = std::max(inference.score_threshold, config.score_threshold);
  model_->setInference(inference);
  model_->eval();
  configureRuntime(config.threads);
}

SegmenterNeeds RiWNetSegmenter::needs() const {
  SegmenterNeeds n;
  n.neighbour_scans = config_.lidar_refine && config_.static_check;
  return n;
}

InstanceMasks RiWNetSegmenter::segment(const cv::Mat& image_t, const cv::Mat& image_t1, const SegmentationContext& ctx) {
  if (image_t.empty()) throw Error("riwnet segmenter: empty image");
  const cv::Mat& next = image_t1.empty() ? image_t : image_t1;
  if (next.size() != image_t.size()) throw Error("riwnet segmenter: images t and t+1 differ in size");
  // Frame t's features come from the last call when its frame t+1 is this frame t.
  if (!sameImage(image_t, previous_t1_)) {
    cached_.clear();
  } else {
    ++reused_;
  }
  const Prediction p = model_->predict(detail::rgbTensor(image_t), detail::rgbTensor(next), &cached_);
  previous_t1_ = next.clone();
  InstanceMasks masks = toInstanceMasks(p, config_.score_threshold);
  if (!config_.lidar_refine || !ctx.scan || !ctx.calib) return masks;
  lidar_motion::MaskRefinementCounts counts;
  lidar_motion::MaskObjects objects;
  masks = lidar_motion::refineMasksWithScan(masks, *ctx.scan, *ctx.calib, {}, &counts, &objects);
  refinement_ += counts;
  if (!config_.static_check) return masks;
  // Every keyframe's neighbours, masks or not: the call also keeps its scan as a later
  // keyframe's far neighbour.
  const std::vector<lidar_motion::NeighbourScan>& neighbours = neighbours_.of(ctx);
  if (objects.empty()) return masks;
  lidar_motion::StaticCheckCounts checked;
  masks = lidar_motion::dropStaticMasks(masks, objects, *ctx.scan, *ctx.calib, neighbours, {}, &checked);
  static_check_ += checked;
  return masks;
}

}  // namespace riw::riwnet
