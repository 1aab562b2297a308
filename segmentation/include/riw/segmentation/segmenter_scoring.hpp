#pragma once
// Scores any MotionSegmenter on labelled frame pairs (`riwslam segment-eval`): the segmenter
// runs once per pair, its masks are matched with the truth by matchFrame (one-to-one Hungarian
// on mask IoU, a pair with IoU >= min_iou is a true positive) and the counts are pooled over
// frames (micro average) per group. Groups exist because the weather subsets share pairs
// ("all" holds every other subset's): each pair is segmented once and counted in all of its groups.
#include <riw/segmentation/instance_metrics.hpp>
#include <riw/segmentation/motion_segmenter.hpp>

#include <functional>
#include <string>
#include <vector>

namespace riw {

/// One labelled frame pair: the images the segmenter sees and frame t's true instance ids.
struct LabelledPair {
  cv::Mat image_t, image_t1;  // BGR, same size
  cv::Mat truth;              // CV_16UC1 ids of image_t, 0 = static
};

/// Pairs loaded one at a time (a dataset never sits in memory), each counted in some groups.
struct ScoringInput {
  std::vector<std::string> groups;               // e.g. the subsets: clear, fog, ...
  std::vector<std::vector<size_t>> pair_groups;  // per pair: the indices of its groups
  std::function<LabelledPair(size_t)> load;      // pair i; throws riw::Error naming the file
  size_t size() const { return pair_groups.size(); }
};

struct ScoringOptions {
  double min_iou = 0.5;     // a matched pair with at least this IoU is a true positive
  int min_true_height = 0;  // true instances with a lower box are ignored (MatchRules)
  bool progress = true;  // a progress line with ETA on stderr
  std::string progress_label = "segment-eval";
};

/// Runs `segmenter` on every pair in input order (a sequence's pairs in frame order let a
/// segmenter reuse frame t+1's features) and returns one InstanceMetrics per group. The context
/// carries the truth mask, as the pipeline's does (only the oracle reads it). An empty id
/// image counts as "nothing moving". Throws riw::Error when a group index is out of range or
/// the segmenter's id image is not CV_16UC1 of the truth's size.
std::vector<InstanceMetrics> scoreSegmenter(MotionSegmenter& segmenter, const ScoringInput& input,
                                            const ScoringOptions& options = {});

/// The same run scored under several rules at once (the segmenter runs once per pair):
/// result[r][g] for rules[r] and group g. options.min_iou and min_true_height are not used.
std::vector<std::vector<InstanceMetrics>> scoreSegmenterUnder(MotionSegmenter& segmenter, const ScoringInput& input,
                                                              const std::vector<MatchRules>& rules,
                                                              const ScoringOptions& options = {});

}  // namespace riw
