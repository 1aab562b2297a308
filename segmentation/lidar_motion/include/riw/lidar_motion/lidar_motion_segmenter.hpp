#pragma once
// The `lidar-motion` segmenter: moving cars of keyframe t from its neighbour scans, no training.
// The scans of t-1 and t+1 come with the context (the segmenter says so in needs()), each goes
// into one range image (projective_alignment.hpp) that serves the ICP refining its predicted
// pose and the see-through test, detectMovingClusters finds the car-sized
// clusters the neighbours see through, and the result is both per-point flags for the scan
// (the dynamic filter removes them in and out of the camera's view) and instance masks of
// image_2 (the clusters' points projected and made dense). Earlier keyframes the segmenter kept
// join as far neighbours: a car in a jam or one creeping moves a few cm between two scans, too
// little to see through, but a second later it has left, and over several time offsets its
// shift fits one velocity (the cluster-shift test, as autolabel has it offline). With frame
// indices in the context the scans are kept by frame (scan_store.hpp), so a scan's image serves
// every keyframe that has it as a neighbour, and keyframe t reuses keyframe t-1's ICP of t-1 -> t
// for its previous scan. The context's later scans (t+2, ..., the pipeline's
// segmentation_lookahead) join as near neighbours when it has frame indices, and are ignored
// without. One segmenter object serves one sequence: its calls share a world frame.
#include <riw/lidar_motion/projective_alignment.hpp>
#include <riw/lidar_motion/scan_alignment.hpp>
#include <riw/lidar_motion/scan_motion.hpp>
#include <riw/lidar_motion/scan_store.hpp>
#include <riw/segmentation/motion_segmenter.hpp>

#include <memory>
#include <optional>
#include <vector>

namespace riw::lidar_motion {

struct LidarMotionSegmenterConfig {
  ScanMotionConfig motion = onlineMotionConfig();
  ScanAlignmentConfig alignment;
  ProjectiveAlignmentConfig projective;  // the ICP's pairing in the neighbours' range images
  // ICP of scan t to a neighbour: kAuto only when the context brings no pose of it, kAlways
  // from the given pose too (the pipeline's poses are up to 19 cm off on the highway before its
  // LiDAR refinement; kitti-mini 01 map DA 74.3 -> 81.0 % with kAlways). From a pose, the
  // pairing is projective in the neighbour's range image; without one (the first frame), a k-d
  // tree search from several starts.
  enum class Refine { kNever, kAuto, kAlways };
  Refine refine_poses = Refine::kAlways;
  int mask_point_radius = 3;   // px, disc drawn per projected point (HDL-64E rows are ~5 px apart)
  int mask_closing = 9;        // px, closing kernel that fills between the rows
  size_t min_mask_points = 10; // projected points a cluster needs for an image mask
  bool image_masks = true;     // false: point flags only (the LiDAR's removal, no visual exclusion)
  // Far neighbours: for each offset (frames back), the kept earlier keyframe nearest to t - offset
  // within far_tolerance frames, at the caller's world poses (SegmentationContext::T_world_t;
  // without them the segmenter chains its own t-1 -> t estimates over consecutive frames),
  // refined like the near ones. Empty: the two-scan test only.
  std::vector<int> far_offsets = {3, 6, 10};
  int far_tolerance = 2;
  // Tracking: the points the most recent keyframe within track_frames found moving (by its
  // tests, not by tracking), at the world poses, are ScanMotion's recently_moving. 0: none.
  int track_frames = 3;
  // From the world poses, which are closer than a constant-velocity guess. The pipeline's need
  // it: the foggy jam's t_err 0.624 % with 0, 0.390 % with 2, 0.391 % with 3; kitti-mini 08's
  // online IoU 24.1 % at 3, 27.7 % at 2 (01: 76.6, 76.5 %).
  int far_icp_iterations = 2;

  /// ScanMotionConfig's defaults with the cluster-shift test on (it runs once the far neighbours
  /// give it min_agreeing_fits time offsets).
  static ScanMotionConfig onlineMotionConfig();
};

/// Options: refine_poses=auto|always|never, max_range=M, min_flagged_share=S, min_flagged_points=N,
/// min_height=M, min_cluster_points=N, see_through_margin=M, mask_point_radius=PX,
/// person_min_extent=M, person_min_height=M, person_max_height=M, person_min_flagged_share=S,
/// image_masks=true|false, far_offsets=3,6,10|none, track_frames=N (0: no tracking), shift_test=true|false, icp_iterations=N (from a
/// prediction, t-1 and t+1), far_icp_iterations=N (0: the world poses as they are); other keys are ignored (compare passes options to every segmenter).
/// Throws riw::Error for a bad value.
LidarMotionSegmenterConfig lidarMotionConfigFromOptions(const SegmenterOptions& options);

class LidarMotionSegmenter final : public MotionSegmenter {
 public:
  explicit LidarMotionSegmenter(LidarMotionSegmenterConfig config = {});
  std::string name() const override { return "lidar-motion"; }
  SegmenterNeeds needs() const override;
  /// Throws riw::Error when the context has no scan or neither neighbour scan.
  InstanceMasks segment(const cv::Mat& image_t, const cv::Mat& image_t1, const SegmentationContext& ctx) override;

 private:
  LidarMotionSegmenterConfig config_;
  // The last estimated motion T_t_t1, the prediction when a context brings none (frames in order).
  std::optional<SE3> last_T_t_t1_;
  // Without frame indices: the neighbours' range images, refilled from keyframe to keyframe.
  NeighbourImage next_image_, previous_image_;
  // With them: the scans of t-1, t+1 and the earlier keyframes (the far neighbours' candidates),
  // their images built once for all the keyframes that use them.
  ScanStore store_;
  std::optional<size_t> last_frame_;

  /// Whether a neighbour's pose is refined by ICP when the context gives `given` of it.
  bool refines(const std::optional<SE3>& given) const;
  /// Frame t's world pose: the context's, else chained from the kept keyframe t-1; nullopt without
  /// a frame index. Forgets the kept world poses when it cannot chain.
  std::optional<SE3> worldPose(const SegmentationContext& ctx, const std::optional<SE3>& T_tm1_t);
  /// The far neighbours of frame t at world pose T_world_t, their poses refined from `source`
  /// when `refine`.
  std::vector<NeighbourScan> farNeighbours(size_t t, const SE3& T_world_t, const std::vector<Eigen::Vector3f>& source,
                                           bool refine);
  /// Points (frame t) that the most recent keyframe within track_frames found moving.
  std::vector<Eigen::Vector3f> recentlyMoving(size_t t, const SE3& T_world_t);
  /// After keyframe t: it becomes a far neighbour candidate (with a world pose) and keeps the
  /// points its tests found moving; the scans no later keyframe reaches are dropped.
  void retire(size_t t, ScanStore::Entry& self, const std::optional<SE3>& T_world_t, const ScanMotion& motion);
};

/// T_neighbour_t: the context's pose `given_T_t_n`, else `fallback_T_t_n`, refined against the
/// neighbour's image as config.refine_poses says (projective ICP from `source`, scan t's
/// usablePoints); without either, a k-d tree ICP of the neighbour to `target` (scan t's, built on
/// first use) from several starts along the driving axis.
SE3 neighbourPose(const NeighbourImage& neighbour, const std::vector<Eigen::Vector3f>& source, const PointCloud& scan_t,
                  std::optional<AlignmentTarget>& target, const std::optional<SE3>& given_T_t_n,
                  const std::optional<SE3>& fallback_T_t_n, const LidarMotionSegmenterConfig& config);

/// Instance masks of `size` from moving clusters: each cluster's points projected into image_2,
/// drawn as discs and closed; ids 1..n in cluster order, nearer clusters drawn over farther ones.
/// A cluster with fewer than min_mask_points projected points gets no mask (its score is absent).
InstanceMasks clusterMasks(const PointCloud& scan, const ScanMotion& motion, const KittiCalibration& calib, cv::Size size,
                           const LidarMotionSegmenterConfig& config);

/// Adds "lidar-motion" to the registry.
void registerSegmenters(SegmenterRegistry& registry);

}  // namespace riw::lidar_motion
