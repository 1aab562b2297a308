#pragma once
// What `riwslam segment-eval` and `riwslam segment` feed a MotionSegmenter: the subsets of a
// segmentation dataset as one ScoringInput, KITTI sequences scored against SemanticKITTI point
// labels, and frame pairs read in order. Any segmenter from the registry plugs in.
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/segmentation/kitti_point_metrics.hpp>
#include <riw/segmentation/motion_segmenter.hpp>
#include <riw/segmentation/moving_point_iou.hpp>
#include <riw/segmentation/segmenter_scoring.hpp>

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace riw::app {

/// The subsets of one dataset root (SegmentationDataset::open(root, {subset, split}) each, so a
/// bad root, subset or split fails here, before any model is loaded). Every distinct pair is
/// listed once, counted in each subset that holds it, in (scene, variant, frame) order.
ScoringInput subsetScoringInput(const std::string& root, const std::vector<std::string>& subsets,
                                const std::string& split);

/// Reads the image pair (t, pairedFrame(t)) of a sequence; going through the frames in order
/// decodes each image once.
class SequencePairReader {
 public:
  SequencePairReader(const KittiSequence& sequence, std::string variant);
  std::pair<cv::Mat, cv::Mat> pair(size_t t);

 private:
  cv::Mat image(size_t i);
  const KittiSequence& sequence_;
  std::string variant_;
  std::map<size_t, cv::Mat> cache_;  // the last two images read
};

/// The scores of a segmenter on a labelled KITTI sequence.
struct KittiScores {
  PointMetricCounts image;   // masks against the labels projected into image_2
  MovingPointCounts points;  // SemanticKITTI-MOS: the segmenter's moving points of the whole scan
  size_t flagged_frames = 0; // frames where the segmenter flagged points itself (else: its masks' points)
};

/// Per-point moving predictions of a segmenter's output for `scan`: its per-point flags when it
/// gives them, else the points projecting into a mask of `ids` (image_2; points outside static).
std::vector<uint8_t> predictedMovingPoints(const cv::Mat& ids, const std::vector<uint8_t>& flags,
                                           const PointCloud& scan, const KittiCalibration& calib);

/// T_world_velo of every frame from KITTI poses (camera 0) at `path`; throws riw::Error naming
/// the file when it does not hold one pose per frame of `sequence`.
std::vector<SE3> readVelodynePoses(const std::string& path, const KittiSequence& sequence);

/// Runs `segmenter` on every frame of a labelled KITTI sequence (image_2, pair t+1 or t-1 for the
/// last) and adds up countPointMetrics against the labels projected into image_2, and the
/// moving-point counts of predictedMovingPoints. The context carries the scan and calibration,
/// and for a segmenter that needs them the scans t-1, t+1 with their poses in frame t from
/// `poses_velo` (T_world_velo per frame; empty: no poses, the segmenter estimates them). Throws
/// riw::Error naming the folder when the sequence has no labels or no image_2. With
/// `overlay_dir`, writes overlay_dir/NNNNNN.png per frame (mask_overlay.hpp's renderLabelledPointOverlay).
KittiScores scoreOnKittiLabels(MotionSegmenter& segmenter, const KittiSequence& sequence, bool progress = true,
                               const PointMetricConfig& config = {}, const std::vector<SE3>& poses_velo = {},
                               const std::string& overlay_dir = "");

}  // namespace riw::app
