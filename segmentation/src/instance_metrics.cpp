#include <riw/segmentation/instance_metrics.hpp>

#include <riw/core/error.hpp>

#include <algorithm>
#include <limits>
#include <map>
#include <string>

#include "mat_text.hpp"
#include <unordered_map>

namespace riw {
namespace {

void checkIdImage(const cv::Mat& m, const char* which) {
  if (m.empty()) throw Error(std::string("instanceIou: ") + which + " id image is empty");
  if (m.type() != CV_16UC1)
    throw Error(std::string("instanceIou: ") + which + " id image must be CV_16UC1, got " + cv::typeToString(m.type()));
}

/// Position of `id` in the ascending list `ids` (which holds it).
size_t indexOf(const std::vector<uint16_t>& ids, uint16_t id) {
  return static_cast<size_t>(std::lower_bound(ids.begin(), ids.end(), id) - ids.begin());
}

/// Kuhn-Munkres with row/column potentials on an n x n cost matrix (row-major), minimising the
/// total cost. Rows are inserted one at a time; each insertion grows a shortest augmenting path
/// over the reduced costs (Dijkstra-like), so the whole run is O(n^3). Returns the column of
/// every row.
std::vector<size_t> minCostAssignment(const std::vector<double>& cost, size_t n) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  constexpr size_t kNone = 0;  // index 0 is the virtual column/row; real ones are 1..n
  std::vector<double> row_potential(n + 1, 0.0), col_potential(n + 1, 0.0);
  std::vector<size_t> row_of_col(n + 1, kNone), previous_col(n + 1, kNone);
  for (size_t row = 1; row <= n; ++row) {
    row_of_col[0] = row;
    size_t col = 0;
    std::vector<double> slack(n + 1, kInf);
    std::vector<bool> visited(n + 1, false);
    do {  // grow the alternating tree until it reaches a free column
      visited[col] = true;
      const size_t r = row_of_col[col];
      double delta = kInf;
      size_t next_col = kNone;
      for (size_t c = 1; c <= n; ++c) {
        if (visited[c]) continue;
        const double reduced = cost[(r - 1) * n + (c - 1)] - row_potential[r] - col_potential[c];
        if (reduced < slack[c]) {
          slack[c] = reduced;
          previous_col[c] = col;
        }
        if (slack[c] < delta) {
          delta = slack[c];
          next_col = c;
        }
      }
      for (size_t c = 0; c <= n; ++c) {
        if (visited[c]) {
          row_potential[row_of_col[c]] += delta;
          col_potential[c] -= delta;
        } else {
          slack[c] -= delta;
        }
      }
      col = next_col;
    } while (row_of_col[col] != kNone);
    do {  // flip the augmenting path back to the root
      const size_t prev = previous_col[col];
      row_of_col[col] = row_of_col[prev];
      col = prev;
    } while (col != kNone);
  }
  std::vector<size_t> col_of_row(n, 0);
  for (size_t c = 1; c <= n; ++c) col_of_row[row_of_col[c] - 1] = c - 1;
  return col_of_row;
}

/// Rows spanned by each id of `ids` (ascending, all present in `truth`).
std::vector<int> trueHeights(const cv::Mat& truth, const std::vector<uint16_t>& ids) {
  std::vector<int> top(ids.size(), truth.rows), bottom(ids.size(), -1);
  for (int y = 0; y < truth.rows; ++y) {
    const uint16_t* t = truth.ptr<uint16_t>(y);
    uint16_t last = 0;  // runs: one lookup per run
    for (int x = 0; x < truth.cols; ++x) {
      if (t[x] == 0 || t[x] == last) continue;
      last = t[x];
      const size_t k = indexOf(ids, last);
      top[k] = std::min(top[k], y);
      bottom[k] = y;
    }
  }
  std::vector<int> height(ids.size());
  for (size_t k = 0; k < ids.size(); ++k) height[k] = bottom[k] - top[k] + 1;
  return height;
}

}  // namespace

IouMatrix instanceIou(const cv::Mat& predicted, const cv::Mat& truth) {
  checkIdImage(predicted, "predicted");
  checkIdImage(truth, "truth");
  if (predicted.size() != truth.size())
    throw Error("instanceIou: predicted id image is " + sizeText(predicted) + " but truth is " + sizeText(truth));

  // One pass: pixel count of every (predicted, true) id pair, background pairs included so that
  // areas come out as row/column sums. Masks are made of runs, so a hash update per run suffices.
  std::unordered_map<uint32_t, uint64_t> joint;
  uint32_t run_key = 0;
  uint64_t run_length = 0;
  for (int y = 0; y < predicted.rows; ++y) {
    const uint16_t* p = predicted.ptr<uint16_t>(y);
    const uint16_t* t = truth.ptr<uint16_t>(y);
    for (int x = 0; x < predicted.cols; ++x) {
      const uint32_t key = (static_cast<uint32_t>(p[x]) << 16) | t[x];
      if (key != run_key) {
        if (run_key != 0) joint[run_key] += run_length;
        run_key = key;
        run_length = 0;
      }
      ++run_length;
    }
  }
  if (run_key != 0) joint[run_key] += run_length;

  std::map<uint16_t, uint64_t> predicted_area, true_area;
  for (const auto& [key, count] : joint) {
    const uint16_t p = static_cast<uint16_t>(key >> 16), t = static_cast<uint16_t>(key & 0xFFFFu);
    if (p != 0) predicted_area[p] += count;
    if (t != 0) true_area[t] += count;
  }
  IouMatrix m;
  for (const auto& [id, area] : predicted_area) {
    m.predicted_ids.push_back(id);
    m.predicted_area.push_back(area);
  }
  for (const auto& [id, area] : true_area) {
    m.true_ids.push_back(id);
    m.true_area.push_back(area);
  }
  m.iou.assign(m.rows() * m.cols(), 0.0);
  m.intersection.assign(m.rows() * m.cols(), 0);
  for (const auto& [key, intersection] : joint) {
    const uint16_t p = static_cast<uint16_t>(key >> 16), t = static_cast<uint16_t>(key & 0xFFFFu);
    if (p == 0 || t == 0) continue;
    const size_t cell = indexOf(m.predicted_ids, p) * m.cols() + indexOf(m.true_ids, t);
    const uint64_t union_area = predicted_area[p] + true_area[t] - intersection;
    m.intersection[cell] = intersection;
    m.iou[cell] = static_cast<double>(intersection) / static_cast<double>(union_area);
  }
  m.true_height = trueHeights(truth, m.true_ids);
  return m;
}

std::vector<std::pair<size_t, size_t>> hungarianMatch(const IouMatrix& m, double min_iou) {
  if (!(min_iou >= 0.0 && min_iou <= 1.0))
    throw Error("hungarianMatch: min_iou must be in [0, 1], got " + std::to_string(min_iou));
  if (m.iou.size() != m.rows() * m.cols())
    throw Error("hungarianMatch: IoU matrix holds " + std::to_string(m.iou.size()) + " values for " +
                std::to_string(m.rows()) + "x" + std::to_string(m.cols()) + " ids");
  std::vector<std::pair<size_t, size_t>> pairs;
  if (m.rows() == 0 || m.cols() == 0) return pairs;

  // Padded to a square with extra rows/columns (no instance) of cost 0; real entries cost -IoU, and 0 when they
  // are below min_iou, so that only pairs that can count compete for the assignment.
  const size_t n = std::max(m.rows(), m.cols());
  std::vector<double> cost(n * n, 0.0);
  for (size_t p = 0; p < m.rows(); ++p)
    for (size_t t = 0; t < m.cols(); ++t)
      if (m.at(p, t) >= min_iou) cost[p * n + t] = -m.at(p, t);

  const std::vector<size_t> col_of_row = minCostAssignment(cost, n);
  for (size_t p = 0; p < m.rows(); ++p) {
    const size_t t = col_of_row[p];
    if (t < m.cols() && m.at(p, t) > 0.0 && m.at(p, t) >= min_iou) pairs.emplace_back(p, t);
  }
  return pairs;
}

FrameMatch matchFrame(const cv::Mat& predicted, const cv::Mat& truth, const MatchRules& rules) {
  return matchFrame(instanceIou(predicted, truth), rules);
}

FrameMatch matchFrame(const IouMatrix& m, const MatchRules& rules) {
  std::vector<bool> ignored(m.cols());
  for (size_t t = 0; t < m.cols(); ++t) ignored[t] = m.true_height[t] < rules.min_true_height;
  FrameMatch frame;
  std::vector<bool> matched(m.rows(), false);
  for (const auto& [p, t] : hungarianMatch(m, rules.min_iou)) {
    matched[p] = true;
    if (ignored[t]) {
      ++frame.ignored_predicted;
      continue;
    }
    ++frame.true_positive;
    frame.iou_sum += m.at(p, t);
  }
  for (size_t t = 0; t < m.cols(); ++t) ignored[t] ? ++frame.ignored_truth : ++frame.truth;
  for (size_t p = 0; p < m.rows(); ++p) {
    if (matched[p]) continue;
    uint64_t on_ignored = 0;
    for (size_t t = 0; t < m.cols(); ++t)
      if (ignored[t]) on_ignored += m.intersection[p * m.cols() + t];
    if (2 * on_ignored >= m.predicted_area[p]) ++frame.ignored_predicted;
  }
  frame.predicted = m.rows() - frame.ignored_predicted;
  return frame;
}

FrameMatch matchFrame(const cv::Mat& predicted, const cv::Mat& truth, double min_iou) {
  return matchFrame(predicted, truth, MatchRules{min_iou, 0});
}

void InstanceMetrics::add(const FrameMatch& frame) {
  if (frame.true_positive > frame.predicted || frame.true_positive > frame.truth)
    throw Error("InstanceMetrics: " + std::to_string(frame.true_positive) + " true positives but " +
                std::to_string(frame.predicted) + " predicted and " + std::to_string(frame.truth) + " true instances");
  ++frames_;
  predicted_ += frame.predicted;
  truth_ += frame.truth;
  true_positive_ += frame.true_positive;
  iou_sum_ += frame.iou_sum;
  ignored_truth_ += frame.ignored_truth;
  ignored_predicted_ += frame.ignored_predicted;
}

void InstanceMetrics::add(const cv::Mat& predicted, const cv::Mat& truth, double min_iou) {
  add(matchFrame(predicted, truth, min_iou));
}

double InstanceMetrics::precision() const {
  if (predicted_ == 0) return truth_ == 0 ? 1.0 : 0.0;
  return static_cast<double>(true_positive_) / static_cast<double>(predicted_);
}

double InstanceMetrics::recall() const {
  if (truth_ == 0) return predicted_ == 0 ? 1.0 : 0.0;
  return static_cast<double>(true_positive_) / static_cast<double>(truth_);
}

double InstanceMetrics::fMeasure() const {
  const double p = precision(), r = recall();
  return p + r > 0.0 ? 2.0 * p * r / (p + r) : 0.0;
}

double InstanceMetrics::meanIou() const {
  return true_positive_ == 0 ? 0.0 : iou_sum_ / static_cast<double>(true_positive_);
}

}  // namespace riw
