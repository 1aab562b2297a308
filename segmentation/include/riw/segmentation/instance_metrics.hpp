#pragma once
// Instance segmentation metrics as in the RiWNet paper's Table 4 (precision, recall, F-measure,
// mask IoU). The paper follows FBMS; we use the usual reading of it: per frame, predicted and true
// instances are paired one-to-one by the Hungarian algorithm on mask IoU, and a pair with
// IoU >= min_iou is a true positive. Optionally, true instances too small to count are ignored,
// as benchmarks with human labels do (KITTI's "moderate" difficulty: a bounding box >= 25 px
// high; Cityscapes' ignore regions): see MatchRules. No LibTorch here: any segmenter's output
// can be scored.
#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace riw {

/// IoU between every predicted and every true instance of one frame. Rows = predicted ids,
/// cols = true ids, each in ascending order; id 0 (background) is not an instance.
struct IouMatrix {
  std::vector<uint16_t> predicted_ids, true_ids;
  std::vector<double> iou;  // row-major, predicted_ids.size() x true_ids.size()
  std::vector<uint64_t> intersection;               // pixels, row-major like iou
  std::vector<uint64_t> predicted_area, true_area;  // pixels, per row / per col
  std::vector<int> true_height;                     // rows spanned by each true instance (its box height)

  size_t rows() const { return predicted_ids.size(); }
  size_t cols() const { return true_ids.size(); }
  /// IoU of predicted instance p (row) and true instance t (col); both indices must be in range.
  double at(size_t p, size_t t) const { return iou[p * true_ids.size() + t]; }
};

/// IoU matrix of two id images (CV_16UC1, 0 = background, same size, non-empty), from one pass
/// over the pixels. Throws riw::Error on a wrong type, a size mismatch or an empty image.
IouMatrix instanceIou(const cv::Mat& predicted, const cv::Mat& truth);

/// Optimal one-to-one assignment maximising the total IoU (Hungarian / Kuhn-Munkres with
/// potentials, O(n^3) on the matrix padded to square, so any rectangular shape is fine).
/// Entries below min_iou take no part in the assignment (as if their IoU were 0), so a pair that
/// counts is never given up for pairs that do not; pairs with IoU < min_iou or no overlap at all
/// are dropped from the result. For min_iou >= 0.5 this is the same as matching on the raw IoUs.
/// Returns (row, col) pairs in ascending row order. Throws riw::Error unless 0 <= min_iou <= 1.
std::vector<std::pair<size_t, size_t>> hungarianMatch(const IouMatrix& m, double min_iou);

/// Counts of one frame: instances on each side, matched pairs and the sum of their IoUs. Ignored
/// instances (MatchRules) are in neither `predicted` nor `truth`.
struct FrameMatch {
  size_t predicted = 0, truth = 0, true_positive = 0;
  double iou_sum = 0;  // over the true-positive pairs
  size_t ignored_truth = 0, ignored_predicted = 0;
};

/// How a frame is scored. A true instance whose box is fewer than `min_true_height` rows high
/// is ignored: it is no miss, and a prediction matched to it (IoU >= min_iou), or lying at least
/// half on ignored true instances, is neither a true nor a false positive. 0 scores every instance.
struct MatchRules {
  double min_iou = 0.5;
  int min_true_height = 0;
};

/// instanceIou + hungarianMatch over all instances (the ignored ones included, so a prediction on
/// a small car cannot be matched to a neighbour instead): a predicted instance matched with
/// IoU >= min_iou to a counted true instance is a true positive; every other predicted instance
/// that is not ignored is a false positive, every other counted true one a miss.
FrameMatch matchFrame(const IouMatrix& m, const MatchRules& rules);  // one pixel pass, several rules
FrameMatch matchFrame(const cv::Mat& predicted, const cv::Mat& truth, const MatchRules& rules);
FrameMatch matchFrame(const cv::Mat& predicted, const cv::Mat& truth, double min_iou = 0.5);

/// Dataset totals, pooled over frames (micro average): precision = TP / predicted,
/// recall = TP / true, F = 2PR / (P + R), meanIou = mean IoU of the true-positive pairs.
/// All are fractions in [0, 1]; an undefined ratio is 0, with one exception: when nothing was
/// predicted and nothing is true, precision = recall = F = 1 (nothing missed, nothing wrong).
/// meanIou is 0 without a true positive. A frame with no truth and no prediction counts in
/// frames() and changes nothing else.
class InstanceMetrics {
 public:
  void add(const FrameMatch& frame);
  void add(const cv::Mat& predicted, const cv::Mat& truth, double min_iou = 0.5);

  double precision() const;
  double recall() const;
  double fMeasure() const;
  double meanIou() const;

  size_t frames() const { return frames_; }
  size_t trueInstances() const { return truth_; }
  size_t predictedInstances() const { return predicted_; }
  size_t truePositives() const { return true_positive_; }
  size_t ignoredTrueInstances() const { return ignored_truth_; }
  size_t ignoredPredictions() const { return ignored_predicted_; }

 private:
  size_t frames_ = 0, predicted_ = 0, truth_ = 0, true_positive_ = 0;
  size_t ignored_truth_ = 0, ignored_predicted_ = 0;
  double iou_sum_ = 0;
};

}  // namespace riw
