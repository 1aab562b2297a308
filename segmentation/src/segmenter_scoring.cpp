#include <riw/segmentation/segmenter_scoring.hpp>

#include <riw/core/error.hpp>
#include <riw/core/progress.hpp>

#include <string>

#include "mat_text.hpp"

namespace riw {

namespace {

/// The segmenter's ids, checked against the truth (a mismatch is the segmenter's bug, not data).
cv::Mat predictedIds(const MotionSegmenter& segmenter, const InstanceMasks& masks, const cv::Mat& truth) {
  if (masks.ids.empty()) return cv::Mat::zeros(truth.size(), CV_16UC1);
  if (masks.ids.type() != CV_16UC1 || masks.ids.size() != truth.size())
    throw Error(segmenter.name() + " segmenter: returned a " + sizeText(masks.ids) + " " +
                cv::typeToString(masks.ids.type()) + " id image for a " + sizeText(truth) + " frame (expected CV_16UC1)");
  return masks.ids;
}

}  // namespace

std::vector<InstanceMetrics> scoreSegmenter(MotionSegmenter& segmenter, const ScoringInput& input,
                                            const ScoringOptions& options) {
  return scoreSegmenterUnder(segmenter, input, {MatchRules{options.min_iou, options.min_true_height}}, options).front();
}

std::vector<std::vector<InstanceMetrics>> scoreSegmenterUnder(MotionSegmenter& segmenter, const ScoringInput& input,
                                                              const std::vector<MatchRules>& rules,
                                                              const ScoringOptions& options) {
  if (rules.empty()) throw Error("scoreSegmenter: no scoring rule given");
  for (const auto& groups : input.pair_groups)
    for (const size_t g : groups)
      if (g >= input.groups.size())
        throw Error("scoreSegmenter: group index " + std::to_string(g) + " but only " +
                    std::to_string(input.groups.size()) + " groups");
  std::vector<std::vector<InstanceMetrics>> metrics(rules.size(), std::vector<InstanceMetrics>(input.groups.size()));
  Progress progress(options.progress_label, input.size(), options.progress);
  for (size_t i = 0; i < input.size(); ++i) {
    const LabelledPair pair = input.load(i);
    SegmentationContext ctx;
    ctx.gt_moving_mask = pair.truth;
    const InstanceMasks masks = segmenter.segment(pair.image_t, pair.image_t1, ctx);
    const IouMatrix iou = instanceIou(predictedIds(segmenter, masks, pair.truth), pair.truth);
    for (size_t r = 0; r < rules.size(); ++r) {
      const FrameMatch match = matchFrame(iou, rules[r]);
      for (const size_t g : input.pair_groups[i]) metrics[r][g].add(match);
    }
    progress.tick();
  }
  progress.done();
  return metrics;
}

}  // namespace riw
