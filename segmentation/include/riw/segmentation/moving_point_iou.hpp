#pragma once
// Point-level moving-object IoU, the SemanticKITTI-MOS metric (Chen et al., "Moving Object
// Segmentation in 3D LiDAR Data: A Learning-based Approach Exploiting Sequential Data", RA-L
// 2021, the benchmark's metric): IoU = TP / (TP + FP + FN) over the moving points of the scans,
// pooled over frames.
// Truth: SemanticKITTI classes 252-259 are moving, every other class static; unlabeled (0) and
// outlier (1) points are ignored, as the MOS benchmark does.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace riw {

struct MovingPointCounts {
  size_t frames = 0;
  size_t true_positives = 0;   // moving, predicted moving
  size_t false_positives = 0;  // static, predicted moving
  size_t false_negatives = 0;  // moving, predicted static
  size_t scored = 0;           // points with a truth (not unlabeled / outlier)
  size_t ignored = 0;          // unlabeled / outlier points

  MovingPointCounts& operator+=(const MovingPointCounts& other);
  /// TP / (TP + FP + FN) in [0, 1]; 1 when nothing is moving and nothing is predicted moving.
  double iou() const;
};

/// Scores one scan: truth_labels are SemanticKITTI labels (class in the low 16 bits),
/// predicted_moving one flag per point (non-zero = moving). Throws riw::Error when the sizes
/// differ. Returns frames = 1.
MovingPointCounts countMovingPoints(const std::vector<uint32_t>& truth_labels, const std::vector<uint8_t>& predicted_moving);

/// Per-point moving flags of SemanticKITTI labels (classes 252-259).
std::vector<uint8_t> movingFlags(const std::vector<uint32_t>& labels);

}  // namespace riw
