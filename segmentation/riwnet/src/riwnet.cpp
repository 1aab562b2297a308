#include <riw/core/error.hpp>
#include <riw/riwnet/riwnet.hpp>

namespace riw::riwnet {

namespace F = torch::nn::functional;

namespace {
std::string sizeText(const torch::Tensor& t) { return std::to_string(t.size(2)) + "x" + std::to_string(t.size(3)); }

/// The config with its derived values filled in (head input channels, FcaNet grid = C2's size).
RiWNetConfig resolved(RiWNetConfig c) {
  c.validate();
  c.head.in_channels = c.neck.channels;
  if (c.neck.fca_height <= 0) c.neck.fca_height = c.input.paddedHeight() / 4;
  if (c.neck.fca_width <= 0) c.neck.fca_width = c.input.paddedWidth() / 4;
  return c;
}
}  // namespace

RiWNetImpl::RiWNetImpl(const RiWNetConfig& config) : config_(resolved(config)) {
  backbone = register_module("backbone", ResNet(config_.backbone));
  neck = register_module("neck", makeNeck(config_.neck, backbone->outChannels()));
  std::vector<std::pair<std::string, std::shared_ptr<torch::nn::Module>>> cells;
  if (config_.temporal.enabled)
    for (int level : config_.temporal.levels)
      cells.emplace_back("p" + std::to_string(level),
                         ConvLSTMCell(config_.neck.channels, config_.neck.channels, config_.temporal.kernel).ptr());
  temporal = register_module("temporal", torch::nn::ModuleDict(cells));
  bbox_head = register_module("bbox_head", SOLOv2Head(config_.head));
  mask_feat_head = register_module("mask_feat_head", MaskFeatureHead(config_.head));
  postprocessor_ = std::make_unique<SoloPostprocessor>(config_.head, config_.inference);
}

void RiWNetImpl::setInference(const InferenceConfig& inference) {
  config_.inference = inference;
  postprocessor_ = std::make_unique<SoloPostprocessor>(config_.head, config_.inference);
}

torch::Tensor RiWNetImpl::prepare(const torch::Tensor& rgb) const {
  return prepare(rgb, config_.input.height, config_.input.width);
}

torch::Tensor RiWNetImpl::prepare(const torch::Tensor& rgb, int64_t height, int64_t width) const {
  torch::Tensor x = rgb.to(torch::kFloat32);
  if (x.size(2) != height || x.size(3) != width)
    x = F::interpolate(x, F::InterpolateFuncOptions()
                              .size(std::vector<int64_t>{height, width})
                              .mode(torch::kBilinear)
                              .align_corners(false));
  const auto opts = torch::TensorOptions().dtype(torch::kFloat32);
  const torch::Tensor mean = torch::tensor({kImageNetMean[0], kImageNetMean[1], kImageNetMean[2]}, opts).view({1, 3, 1, 1});
  const torch::Tensor std = torch::tensor({kImageNetStd[0], kImageNetStd[1], kImageNetStd[2]}, opts).view({1, 3, 1, 1});
  x = (x - mean) / std;
  const int64_t m = config_.input.pad_multiple;
  const int64_t pad_h = (height + m - 1) / m * m - height, pad_w = (width + m - 1) / m * m - width;
  if (pad_h == 0 && pad_w == 0) return x;
  return F::pad(x, F::PadFuncOptions({0, pad_w, 0, pad_h}));
}

FrameFeatures RiWNetImpl::features(const torch::Tensor& prepared) { return neck->forward(backbone->forward(prepared)); }

FrameFeatures RiWNetImpl::fuseTemporal(const FrameFeatures& t, const FrameFeatures& t1) {
  FrameFeatures fused = t;
  for (int level : config_.temporal.levels) {
    const auto index = static_cast<size_t>(level - 2);
    auto* cell = temporal["p" + std::to_string(level)]->as<ConvLSTMCell>();
    const auto state = cell->forward(t1[index], {});
    fused[index] = cell->forward(t[index], state).first;
  }
  return fused;
}

HeadOutput RiWNetImpl::head(const FrameFeatures& p) {
  HeadOutput out;
  std::tie(out.category, out.kernels) = bbox_head->forward(p);
  out.mask_features = mask_feat_head->forward(p);
  return out;
}

HeadOutput RiWNetImpl::candidateHead(const FrameFeatures& p) {
  HeadOutput out;
  const int64_t e = config_.head.kernel_channels;
  bool any = false;
  for (size_t level = 0; level < config_.head.grids.size(); ++level) {
    const torch::Tensor input = bbox_head->levelInput(p, level);
    const torch::Tensor category = bbox_head->categoryLogits(input);
    out.category.push_back(category);
    const int64_t s = config_.head.grids[level];
    // Post-processing only looks at cells scoring above the threshold (after a peak keep that
    // can only lower scores), so those are the only cells that need a kernel.
    const torch::Tensor cells =
        (category[0].sigmoid() >= config_.inference.score_threshold).any(0).flatten().nonzero().flatten();
    torch::Tensor kernels = torch::zeros({1, e, s, s}, category.options());
    if (cells.numel() > 0) {
      any = true;
      kernels.view({e, s * s}).index_copy_(1, cells, bbox_head->kernelsAt(bbox_head->kernelFeatures(input), cells));
    }
    out.kernels.push_back(kernels);
  }
  out.mask_features = any ? mask_feat_head->forward(p)
                          : torch::zeros({1, e, p[0].size(2), p[0].size(3)}, p[0].options());
  return out;
}

std::pair<FrameFeatures, FrameFeatures> RiWNetImpl::pairFeatures(const torch::Tensor& prepared_t, const torch::Tensor& prepared_t1,
                                                                const FrameFeatures& features_t) {
  if (!config_.temporal.enabled) return {features_t.empty() ? features(prepared_t) : features_t, {}};
  if (!features_t.empty()) return {features_t, features(prepared_t1)};
  // Both frames in one batch: one pass through backbone and neck.
  const int64_t b = prepared_t.size(0);
  FrameFeatures ft, ft1;
  for (const torch::Tensor& level : features(torch::cat({prepared_t, prepared_t1}, 0))) {
    ft.push_back(level.narrow(0, 0, b));
    ft1.push_back(level.narrow(0, b, b));
  }
  return {ft, ft1};
}

HeadOutput RiWNetImpl::trainingHead(const FrameFeatures& p, const std::vector<std::vector<LevelTargets>>& targets) {
  HeadOutput out;
  const int64_t e = config_.head.kernel_channels, batch = p[0].size(0);
  for (size_t level = 0; level < config_.head.grids.size(); ++level) {
    const torch::Tensor input = bbox_head->levelInput(p, level);
    out.category.push_back(bbox_head->categoryLogits(input));
    const int64_t s = config_.head.grids[level];
    bool any = false;
    for (int64_t b = 0; b < batch; ++b) any = any || targets[static_cast<size_t>(b)][level].positive_index.numel() > 0;
    if (!any) {
      out.kernels.push_back(torch::zeros({batch, e, s, s}, input.options()));
      continue;
    }
    const torch::Tensor features = bbox_head->kernelFeatures(input);
    std::vector<torch::Tensor> per_image;
    for (int64_t b = 0; b < batch; ++b) {
      const torch::Tensor cells = targets[static_cast<size_t>(b)][level].positive_index;
      torch::Tensor k = torch::zeros({e, s * s}, input.options());
      if (cells.numel() > 0) k = k.index_copy(1, cells, bbox_head->kernelsAt(features.narrow(0, b, 1), cells));
      per_image.push_back(k.view({e, s, s}));
    }
    out.kernels.push_back(torch::stack(per_image));
  }
  out.mask_features = mask_feat_head->forward(p);
  return out;
}

RiWNetOutput RiWNetImpl::forward(const torch::Tensor& prepared_t, const torch::Tensor& prepared_t1,
                                 const FrameFeatures& features_t) {
  RiWNetOutput out;
  FrameFeatures ft;
  std::tie(ft, out.features_t1) = pairFeatures(prepared_t, prepared_t1, features_t);
  out.head = head(config_.temporal.enabled ? fuseTemporal(ft, out.features_t1) : ft);
  return out;
}

LossTerms RiWNetImpl::loss(const torch::Tensor& prepared_t, const torch::Tensor& prepared_t1,
                           const std::vector<GroundTruth>& gt) {
  if (static_cast<int64_t>(gt.size()) != prepared_t.size(0)) throw Error("RiWNet loss: one ground truth per image is needed");
  auto [ft, ft1] = pairFeatures(prepared_t, prepared_t1, {});
  const FrameFeatures fused = config_.temporal.enabled ? fuseTemporal(ft, ft1) : ft;
  // The mask features are at 1/4 of the prepared size.
  const int64_t fh = prepared_t.size(2) / 4, fw = prepared_t.size(3) / 4;
  std::vector<std::vector<LevelTargets>> targets;
  for (const GroundTruth& g : gt) targets.push_back(assignTargets(g, config_.head, fh, fw));
  return soloLoss(trainingHead(fused, targets), targets, config_.head, config_.loss.dice_weight, config_.loss.focal_gamma,
                  config_.loss.focal_alpha);
}

void RiWNetImpl::checkImages(const torch::Tensor& rgb_t, const torch::Tensor& rgb_t1) const {
  auto check = [](const torch::Tensor& t, const char* which) {
    if (!t.defined() || t.numel() == 0) throw Error(std::string("RiWNet: image ") + which + " is empty");
    if (t.dim() != 4 || t.size(0) != 1)
      throw Error(std::string("RiWNet: image ") + which + " must be [1, 3, H, W], got " + std::to_string(t.dim()) + " dimensions");
    if (t.size(1) != 3)
      throw Error(std::string("RiWNet: image ") + which + " has " + std::to_string(t.size(1)) + " channels, expected 3 (RGB)");
  };
  check(rgb_t, "t");
  if (!config_.temporal.enabled) return;
  check(rgb_t1, "t+1");
  if (rgb_t.size(2) != rgb_t1.size(2) || rgb_t.size(3) != rgb_t1.size(3))
    throw Error("RiWNet: images t and t+1 differ in size (" + sizeText(rgb_t) + " vs " + sizeText(rgb_t1) + ")");
}

Prediction RiWNetImpl::predict(const torch::Tensor& rgb_t, const torch::Tensor& rgb_t1, FrameFeatures* reuse) {
  checkImages(rgb_t, rgb_t1);
  torch::NoGradGuard no_grad;
  const torch::Tensor pt = prepare(rgb_t);
  const torch::Tensor pt1 = config_.temporal.enabled ? prepare(rgb_t1) : torch::Tensor();
  auto [ft, ft1] = pairFeatures(pt, pt1, reuse ? *reuse : FrameFeatures{});
  const HeadOutput head_out = candidateHead(config_.temporal.enabled ? fuseTemporal(ft, ft1) : ft);
  if (reuse) *reuse = std::move(ft1);
  return finish(postprocessor_->run(head_out, 0), rgb_t.size(2), rgb_t.size(3));
}

Prediction RiWNetImpl::finish(const Instances& instances, int64_t height, int64_t width) const {
  Prediction p;
  p.scores = instances.scores;
  p.labels = instances.labels;
  const int64_t n = instances.scores.size(0);
  if (n == 0) {
    p.masks = torch::zeros({0, height, width}, torch::kBool);
    return p;
  }
  // Padding off, then bilinear to the original size; only the kept masks are thresholded.
  const torch::Tensor cropped = instances.masks.narrow(1, 0, config_.input.height).narrow(2, 0, config_.input.width);
  const torch::Tensor full = F::interpolate(cropped.unsqueeze(0), F::InterpolateFuncOptions()
                                                                       .size(std::vector<int64_t>{height, width})
                                                                       .mode(torch::kBilinear)
                                                                       .align_corners(false))
                                 .squeeze(0);
  p.masks = full > config_.inference.mask_threshold;
  return p;
}

InstanceMasks paintInstances(const torch::Tensor& masks, const torch::Tensor& scores, double score_threshold) {
  InstanceMasks out;
  const int64_t h = masks.size(1), w = masks.size(2);
  out.ids = cv::Mat::zeros(static_cast<int>(h), static_cast<int>(w), CV_16UC1);
  const torch::Tensor s = scores.to(torch::kFloat32).contiguous();
  const torch::Tensor order = std::get<1>(s.sort(/*stable=*/true, 0, /*descending=*/true)).contiguous();
  const float* score = s.data_ptr<float>();
  const int64_t* index = order.data_ptr<int64_t>();
  uint16_t next_id = 1;
  // Highest score first: each instance takes the pixels no better instance took; one that
  // is left with none gets no id.
  for (int64_t k = 0; k < order.size(0) && next_id < 65535; ++k) {
    const int64_t i = index[k];
    if (score[i] < score_threshold) break;
    const torch::Tensor mask = masks[i].to(torch::kUInt8).contiguous();
    const cv::Mat m(static_cast<int>(h), static_cast<int>(w), CV_8UC1, const_cast<uint8_t*>(mask.data_ptr<uint8_t>()));
    const cv::Mat free = m & (out.ids == 0);
    if (cv::countNonZero(free) == 0) continue;
    out.ids.setTo(next_id, free);
    out.scores[next_id++] = score[i];
  }
  return out;
}

InstanceMasks toInstanceMasks(const Prediction& prediction, double score_threshold) {
  return paintInstances(prediction.masks, prediction.scores, score_threshold);
}

}  // namespace riw::riwnet
