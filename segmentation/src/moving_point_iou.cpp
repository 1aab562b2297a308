#include <riw/core/error.hpp>
#include <riw/core/point_cloud.hpp>
#include <riw/segmentation/moving_point_iou.hpp>

#include <string>

namespace riw {

MovingPointCounts& MovingPointCounts::operator+=(const MovingPointCounts& o) {
  frames += o.frames;
  true_positives += o.true_positives;
  false_positives += o.false_positives;
  false_negatives += o.false_negatives;
  scored += o.scored;
  ignored += o.ignored;
  return *this;
}

double MovingPointCounts::iou() const {
  const size_t union_size = true_positives + false_positives + false_negatives;
  return union_size == 0 ? 1.0 : static_cast<double>(true_positives) / static_cast<double>(union_size);
}

MovingPointCounts countMovingPoints(const std::vector<uint32_t>& truth_labels, const std::vector<uint8_t>& predicted_moving) {
  if (truth_labels.size() != predicted_moving.size())
    throw Error("moving-point IoU: " + std::to_string(predicted_moving.size()) + " predicted flags for " +
                std::to_string(truth_labels.size()) + " labelled points");
  MovingPointCounts c;
  c.frames = 1;
  for (size_t i = 0; i < truth_labels.size(); ++i) {
    const uint16_t cls = labelClass(truth_labels[i]);
    if (cls == 0 || cls == 1) {
      ++c.ignored;
      continue;
    }
    ++c.scored;
    const bool truth = isMovingClass(cls), predicted = predicted_moving[i] != 0;
    c.true_positives += truth && predicted;
    c.false_positives += !truth && predicted;
    c.false_negatives += truth && !predicted;
  }
  return c;
}

std::vector<uint8_t> movingFlags(const std::vector<uint32_t>& labels) {
  std::vector<uint8_t> f(labels.size());
  for (size_t i = 0; i < labels.size(); ++i) f[i] = isMovingClass(labelClass(labels[i])) ? 1 : 0;
  return f;
}

}  // namespace riw
