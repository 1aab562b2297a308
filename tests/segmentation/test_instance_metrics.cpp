#include <riw/core/error.hpp>
#include <riw/segmentation/instance_metrics.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <set>
#include <string>

namespace riw {
namespace {

/// A rows x cols CV_16UC1 id image with the given rectangles painted in order.
cv::Mat idImage(int rows, int cols, const std::vector<std::pair<cv::Rect, uint16_t>>& boxes = {}) {
  cv::Mat ids = cv::Mat::zeros(rows, cols, CV_16UC1);
  for (const auto& [box, id] : boxes) ids(box).setTo(id);
  return ids;
}

IouMatrix matrix(size_t rows, size_t cols, std::vector<double> iou) {
  IouMatrix m;
  for (size_t i = 0; i < rows; ++i) m.predicted_ids.push_back(static_cast<uint16_t>(i + 1));
  for (size_t i = 0; i < cols; ++i) m.true_ids.push_back(static_cast<uint16_t>(i + 1));
  m.iou = std::move(iou);
  return m;
}

double totalIou(const IouMatrix& m, const std::vector<std::pair<size_t, size_t>>& pairs) {
  double total = 0;
  for (const auto& [p, t] : pairs) total += m.at(p, t);
  return total;
}

/// Best total IoU of any one-to-one assignment, by trying every permutation of the longer side.
double bruteForceBest(const IouMatrix& m) {
  const bool rows_short = m.rows() <= m.cols();
  std::vector<size_t> perm(rows_short ? m.cols() : m.rows());
  std::iota(perm.begin(), perm.end(), 0);
  double best = 0;
  do {
    double total = 0;
    for (size_t k = 0; k < std::min(m.rows(), m.cols()); ++k) total += rows_short ? m.at(k, perm[k]) : m.at(perm[k], k);
    best = std::max(best, total);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

template <typename F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no riw::Error)";
}

TEST(InstanceIou, OverlappingRectanglesExactValue) {
  // Two 4x4 squares offset by (2, 2): intersection 2x2 = 4, union 16 + 16 - 4 = 28.
  const cv::Mat predicted = idImage(10, 10, {{cv::Rect(0, 0, 4, 4), 7}});
  const cv::Mat truth = idImage(10, 10, {{cv::Rect(2, 2, 4, 4), 300}, {cv::Rect(8, 8, 2, 2), 5}});
  const IouMatrix m = instanceIou(predicted, truth);
  EXPECT_EQ(m.predicted_ids, std::vector<uint16_t>({7}));
  EXPECT_EQ(m.true_ids, std::vector<uint16_t>({5, 300}));  // ascending, not in paint order
  ASSERT_EQ(m.iou.size(), 2u);
  EXPECT_DOUBLE_EQ(m.at(0, 0), 0.0);
  EXPECT_DOUBLE_EQ(m.at(0, 1), 4.0 / 28.0);
}

TEST(InstanceIou, ReadsNonContinuousViews) {
  const cv::Mat big_predicted = idImage(20, 30, {{cv::Rect(5, 5, 10, 4), 1}, {cv::Rect(5, 9, 10, 6), 2}});
  const cv::Mat big_truth = idImage(20, 30, {{cv::Rect(5, 5, 10, 10), 3}});
  const cv::Rect roi(3, 2, 20, 15);
  const cv::Mat view_predicted = big_predicted(roi), view_truth = big_truth(roi);
  ASSERT_FALSE(view_predicted.isContinuous());
  const IouMatrix from_view = instanceIou(view_predicted, view_truth);
  const IouMatrix from_copy = instanceIou(view_predicted.clone(), view_truth.clone());
  EXPECT_EQ(from_view.iou, from_copy.iou);
  EXPECT_DOUBLE_EQ(from_view.at(0, 0), 0.4);
  EXPECT_DOUBLE_EQ(from_view.at(1, 0), 0.6);
}

TEST(InstanceIou, RejectsWrongTypeSizeOrEmptyImage) {
  const cv::Mat ids = idImage(10, 10);
  const std::string type_error = errorOf([&] { instanceIou(cv::Mat::zeros(10, 10, CV_8UC1), ids); });
  EXPECT_NE(type_error.find("predicted id image must be CV_16UC1, got CV_8UC1"), std::string::npos) << type_error;
  const std::string signed_error = errorOf([&] { instanceIou(ids, cv::Mat::zeros(10, 10, CV_16SC1)); });
  EXPECT_NE(signed_error.find("truth id image must be CV_16UC1, got CV_16SC1"), std::string::npos) << signed_error;
  const std::string size_error = errorOf([&] { instanceIou(ids, idImage(10, 12)); });
  EXPECT_NE(size_error.find("predicted id image is 10x10 but truth is 12x10"), std::string::npos) << size_error;
  const std::string empty_error = errorOf([&] { matchFrame(ids, cv::Mat()); });
  EXPECT_NE(empty_error.find("truth id image is empty"), std::string::npos) << empty_error;
  for (const std::string& e : {type_error, signed_error, size_error, empty_error})
    EXPECT_EQ(e.find('\n'), std::string::npos);
}

TEST(HungarianMatch, FindsTheOptimumWhereGreedyFails) {
  // Greedy takes the best pair (0,0) = 0.6 and is left with (1,1) = 0: total 0.6, one match.
  // The optimum crosses over: (0,1) + (1,0) = 0.55 + 0.55 = 1.1, two matches.
  const IouMatrix m = matrix(2, 2, {0.6, 0.55, 0.55, 0.0});
  const auto pairs = hungarianMatch(m, 0.5);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0], std::make_pair(size_t{0}, size_t{1}));
  EXPECT_EQ(pairs[1], std::make_pair(size_t{1}, size_t{0}));
  EXPECT_DOUBLE_EQ(totalIou(m, pairs), 1.1);
}

TEST(HungarianMatch, EqualsBruteForceOnRandomRectangularMatrices) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> uniform(0.01, 1.0);
  const std::vector<std::pair<size_t, size_t>> shapes = {{1, 1}, {3, 3}, {4, 4}, {2, 5}, {5, 2}, {6, 6}, {3, 7}};
  for (const auto& [rows, cols] : shapes)
    for (int trial = 0; trial < 5; ++trial) {
      std::vector<double> iou(rows * cols);
      for (double& v : iou) v = uniform(rng);
      const IouMatrix m = matrix(rows, cols, iou);
      const auto pairs = hungarianMatch(m, 0.0);
      ASSERT_EQ(pairs.size(), std::min(rows, cols));  // all entries > 0: everything is paired
      std::set<size_t> used_rows, used_cols;
      for (const auto& [p, t] : pairs) {
        used_rows.insert(p);
        used_cols.insert(t);
      }
      EXPECT_EQ(used_rows.size(), pairs.size());
      EXPECT_EQ(used_cols.size(), pairs.size());
      EXPECT_NEAR(totalIou(m, pairs), bruteForceBest(m), 1e-12) << rows << "x" << cols << " trial " << trial;
    }
}

TEST(HungarianMatch, PairsBelowThresholdDoNotCompete) {
  // On raw IoUs the optimum is (0,1) + (1,0) = 0.8, both under 0.42: no match at all. Only (0,0)
  // can count, so it must be the one kept.
  const IouMatrix m = matrix(2, 2, {0.45, 0.40, 0.40, 0.0});
  const auto pairs = hungarianMatch(m, 0.42);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0], std::make_pair(size_t{0}, size_t{0}));
}

TEST(HungarianMatch, EmptySidesAndBadThreshold) {
  EXPECT_TRUE(hungarianMatch(matrix(0, 3, {}), 0.5).empty());
  EXPECT_TRUE(hungarianMatch(matrix(2, 0, {}), 0.5).empty());
  EXPECT_TRUE(hungarianMatch(matrix(2, 2, {0, 0, 0, 0}), 0.0).empty());  // no overlap is no match
  EXPECT_NE(errorOf([] { hungarianMatch(matrix(1, 1, {1.0}), 1.5); }).find("min_iou must be in [0, 1]"), std::string::npos);
  EXPECT_NE(errorOf([] { hungarianMatch(matrix(1, 1, {1.0}), std::nan("")); }).find("min_iou"), std::string::npos);
  EXPECT_NE(errorOf([] { hungarianMatch(matrix(2, 2, {1.0}), 0.5); }).find("holds 1 values for 2x2"), std::string::npos);
}

// One true 10x10 car predicted as a 10x6 top part (IoU 60/100) and a 10x4 bottom part (40/100).
cv::Mat splitTruth() { return idImage(20, 20, {{cv::Rect(0, 0, 10, 10), 1}}); }
cv::Mat splitPrediction() { return idImage(20, 20, {{cv::Rect(0, 0, 10, 6), 1}, {cv::Rect(0, 6, 10, 4), 2}}); }
// Two true cars, 10x10 and 5x10, predicted as one 15x10 mask: IoU 100/150 and 50/150.
cv::Mat mergedTruth() { return idImage(20, 20, {{cv::Rect(0, 0, 10, 10), 1}, {cv::Rect(10, 0, 5, 10), 2}}); }
cv::Mat mergedPrediction() { return idImage(20, 20, {{cv::Rect(0, 0, 15, 10), 9}}); }

TEST(MatchFrame, SplitInstanceIsOneHitAndOneFalsePositive) {
  const FrameMatch f = matchFrame(splitPrediction(), splitTruth());
  EXPECT_EQ(f.predicted, 2u);
  EXPECT_EQ(f.truth, 1u);
  EXPECT_EQ(f.true_positive, 1u);
  EXPECT_DOUBLE_EQ(f.iou_sum, 0.6);
  // At a threshold above 0.6 the larger half no longer counts.
  EXPECT_EQ(matchFrame(splitPrediction(), splitTruth(), 0.61).true_positive, 0u);
}

TEST(MatchFrame, MergedInstancesGiveAtMostOneHit) {
  const FrameMatch f = matchFrame(mergedPrediction(), mergedTruth());
  EXPECT_EQ(f.predicted, 1u);
  EXPECT_EQ(f.truth, 2u);
  EXPECT_EQ(f.true_positive, 1u);
  EXPECT_DOUBLE_EQ(f.iou_sum, 2.0 / 3.0);
  // Even with no threshold the one mask pairs with one car only.
  EXPECT_EQ(matchFrame(mergedPrediction(), mergedTruth(), 0.0).true_positive, 1u);
}

TEST(MatchFrame, PureFalsePositive) {
  const cv::Mat blob = idImage(20, 20, {{cv::Rect(12, 12, 5, 5), 4}});
  const FrameMatch no_truth = matchFrame(blob, idImage(20, 20));
  EXPECT_EQ(no_truth.predicted, 1u);
  EXPECT_EQ(no_truth.truth, 0u);
  EXPECT_EQ(no_truth.true_positive, 0u);
  const FrameMatch elsewhere = matchFrame(blob, splitTruth(), 0.0);  // disjoint from the car
  EXPECT_EQ(elsewhere.predicted, 1u);
  EXPECT_EQ(elsewhere.truth, 1u);
  EXPECT_EQ(elsewhere.true_positive, 0u);
  EXPECT_DOUBLE_EQ(elsewhere.iou_sum, 0.0);
}

/// Car A 30 rows high, B 10 and C 12 (too small at a 25 px minimum); predictions: exact on A
/// (1) and B (2), 60 % on C at IoU 0.375 (3), 40 % on C (5), and one on nothing (4).
cv::Mat smallCarsTruth() {
  return idImage(80, 100, {{cv::Rect(0, 40, 20, 30), 1}, {cv::Rect(30, 0, 10, 10), 2}, {cv::Rect(60, 0, 10, 12), 3}});
}
cv::Mat smallCarsPrediction() {
  return idImage(80, 100,
                 {{cv::Rect(0, 40, 20, 30), 1}, {cv::Rect(30, 0, 10, 10), 2}, {cv::Rect(60, 0, 10, 6), 3},
                  {cv::Rect(70, 0, 4, 10), 3}, {cv::Rect(80, 60, 10, 10), 4}, {cv::Rect(60, 6, 10, 4), 5},
                  {cv::Rect(50, 12, 10, 6), 5}});
}

TEST(MatchFrame, TrueInstancesBelowTheMinimumHeightAreIgnoredWithTheirPredictions) {
  const IouMatrix m = instanceIou(smallCarsPrediction(), smallCarsTruth());
  EXPECT_EQ(m.true_height, (std::vector<int>{30, 10, 12}));
  EXPECT_EQ(m.true_area, (std::vector<uint64_t>{600, 100, 120}));
  EXPECT_EQ(m.predicted_area, (std::vector<uint64_t>{600, 100, 100, 100, 100}));
  EXPECT_EQ(m.intersection[2 * 3 + 2], 60u);  // prediction 3 on C
  EXPECT_DOUBLE_EQ(m.at(2, 2), 60.0 / 160.0);
  // Every instance counts: A and B found; 3, 4 and 5 are false positives.
  const FrameMatch all = matchFrame(smallCarsPrediction(), smallCarsTruth(), MatchRules{0.5, 0});
  EXPECT_EQ(all.truth, 3u);
  EXPECT_EQ(all.predicted, 5u);
  EXPECT_EQ(all.true_positive, 2u);
  EXPECT_EQ(all.ignored_truth + all.ignored_predicted, 0u);
  EXPECT_DOUBLE_EQ(all.iou_sum, 2.0);
  // Boxes >= 25 rows: B and C ignored; 2 (matched to B) and 3 (60 % on C) go with them; 5 lies
  // only 40 % on C and stays a false positive, as does 4.
  const FrameMatch moderate = matchFrame(smallCarsPrediction(), smallCarsTruth(), MatchRules{0.5, 25});
  EXPECT_EQ(moderate.truth, 1u);
  EXPECT_EQ(moderate.ignored_truth, 2u);
  EXPECT_EQ(moderate.true_positive, 1u);
  EXPECT_EQ(moderate.predicted, 3u);
  EXPECT_EQ(moderate.ignored_predicted, 2u);
  EXPECT_DOUBLE_EQ(moderate.iou_sum, 1.0);
  // "Fewer rows than the minimum": B (10 rows) counts at 10 and is ignored at 11, C (12) counts.
  const FrameMatch at10 = matchFrame(smallCarsPrediction(), smallCarsTruth(), MatchRules{0.5, 10});
  EXPECT_EQ(at10.truth, 3u);
  EXPECT_EQ(at10.true_positive, 2u);
  const FrameMatch at11 = matchFrame(smallCarsPrediction(), smallCarsTruth(), MatchRules{0.5, 11});
  EXPECT_EQ(at11.truth, 2u);
  EXPECT_EQ(at11.ignored_truth, 1u);
  EXPECT_EQ(at11.true_positive, 1u);
  EXPECT_EQ(at11.predicted, 4u);  // 3 is now a false positive on a counted car
  EXPECT_EQ(at11.ignored_predicted, 1u);
  // Pooled: P = 1/3, R = 1 at 25 rows; the ignored counts add up.
  InstanceMetrics metrics;
  metrics.add(moderate);
  metrics.add(moderate);
  EXPECT_DOUBLE_EQ(metrics.precision(), 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(metrics.recall(), 1.0);
  EXPECT_EQ(metrics.ignoredTrueInstances(), 4u);
  EXPECT_EQ(metrics.ignoredPredictions(), 4u);
}

TEST(MatchFrame, BoxHeightSpansGapsInAnOccludedInstance) {
  // A car cut in two by a pole: rows 0-9 and 20-29 belong to it, so its box is 30 rows high.
  const cv::Mat truth = idImage(40, 40, {{cv::Rect(0, 0, 10, 10), 7}, {cv::Rect(0, 20, 10, 10), 7}});
  const IouMatrix m = instanceIou(idImage(40, 40), truth);
  EXPECT_EQ(m.true_height, (std::vector<int>{30}));
  EXPECT_EQ(matchFrame(idImage(40, 40), truth, MatchRules{0.5, 30}).truth, 1u);
  EXPECT_EQ(matchFrame(idImage(40, 40), truth, MatchRules{0.5, 31}).ignored_truth, 1u);
}

TEST(InstanceMetrics, EmptyFramesAddNothing) {
  InstanceMetrics metrics;
  EXPECT_DOUBLE_EQ(metrics.precision(), 1.0);  // nothing predicted, nothing true
  EXPECT_DOUBLE_EQ(metrics.recall(), 1.0);
  EXPECT_DOUBLE_EQ(metrics.fMeasure(), 1.0);
  EXPECT_DOUBLE_EQ(metrics.meanIou(), 0.0);
  metrics.add(idImage(8, 8), idImage(8, 8));
  EXPECT_EQ(metrics.frames(), 1u);
  EXPECT_EQ(metrics.predictedInstances(), 0u);
  EXPECT_EQ(metrics.trueInstances(), 0u);
  EXPECT_DOUBLE_EQ(metrics.precision(), 1.0);

  metrics.add(idImage(8, 8, {{cv::Rect(1, 1, 2, 2), 3}}), idImage(8, 8));  // a false positive
  EXPECT_DOUBLE_EQ(metrics.precision(), 0.0);
  EXPECT_DOUBLE_EQ(metrics.recall(), 0.0);  // undefined (no truth) -> 0
  EXPECT_DOUBLE_EQ(metrics.fMeasure(), 0.0);
  metrics.add(idImage(8, 8), idImage(8, 8));
  EXPECT_EQ(metrics.frames(), 3u);
  EXPECT_EQ(metrics.predictedInstances(), 1u);

  InstanceMetrics missed;
  missed.add(idImage(8, 8), idImage(8, 8, {{cv::Rect(1, 1, 2, 2), 3}}));  // a miss
  EXPECT_DOUBLE_EQ(missed.precision(), 0.0);  // undefined (nothing predicted) -> 0
  EXPECT_DOUBLE_EQ(missed.recall(), 0.0);
  EXPECT_DOUBLE_EQ(missed.fMeasure(), 0.0);
}

TEST(InstanceMetrics, AggregatesOverFramesToHandComputedValues) {
  InstanceMetrics metrics;
  metrics.add(splitPrediction(), splitTruth());    // 2 predicted, 1 true, 1 TP at 0.6
  metrics.add(mergedPrediction(), mergedTruth());  // 1 predicted, 2 true, 1 TP at 2/3
  metrics.add(idImage(20, 20, {{cv::Rect(0, 0, 3, 3), 1}}), idImage(20, 20));  // 1 predicted
  const cv::Rect car(4, 4, 6, 3);
  metrics.add(idImage(20, 20, {{car, 4}}), idImage(20, 20, {{car, 8}}));  // same mask: 1 TP at 1.0
  metrics.add(idImage(20, 20), idImage(20, 20));  // empty frame
  EXPECT_EQ(metrics.frames(), 5u);
  EXPECT_EQ(metrics.predictedInstances(), 5u);
  EXPECT_EQ(metrics.trueInstances(), 4u);
  EXPECT_EQ(metrics.truePositives(), 3u);
  EXPECT_DOUBLE_EQ(metrics.precision(), 3.0 / 5.0);
  EXPECT_DOUBLE_EQ(metrics.recall(), 3.0 / 4.0);
  EXPECT_DOUBLE_EQ(metrics.fMeasure(), 2.0 / 3.0);  // 2 * 0.6 * 0.75 / 1.35
  EXPECT_DOUBLE_EQ(metrics.meanIou(), 34.0 / 45.0);  // (0.6 + 2/3 + 1) / 3
}

TEST(InstanceMetrics, RejectsInconsistentFrameCounts) {
  InstanceMetrics metrics;
  FrameMatch bad;
  bad.predicted = 1;
  bad.truth = 2;
  bad.true_positive = 2;
  EXPECT_NE(errorOf([&] { metrics.add(bad); }).find("2 true positives but 1 predicted"), std::string::npos);
  EXPECT_EQ(metrics.frames(), 0u);
}

}  // namespace
}  // namespace riw
