#pragma once
// Masks of objects that the scans show standing still. A network that sees one image pair at a
// time marks parked cars as moving (kitti-mini 05: about one false instance a frame), and a mask
// cut to its car (mask_refinement.hpp) keeps a real car, moving or not. The neighbour scans
// decide: the car's cluster is registered to each neighbour's points around it from no shift
// (cluster_shift.hpp's translation-only ICP), at poses that ICP refined. A parked car fits in
// place against both t-1 and t+1; a moving one fits shifted, or not at all. Only positive
// evidence drops a mask: a cluster too small, or one whose surfaces do not pin a shift down in
// every horizontal direction (a car's flank alone slides along itself), keeps it.
// A mask cut to a structure larger than a car (a guardrail, a hedge, a car merged with either:
// kitti-mini 01's masks under the cars behind the guardrail) has no rigid car to register; it is
// kept only when the neighbours see through enough of its points there (the see-through test of
// scan_motion.hpp on the cluster's points inside the mask): a car that drove on, not the rail.
#include <riw/lidar_motion/cluster_shift.hpp>
#include <riw/lidar_motion/lidar_motion_segmenter.hpp>
#include <riw/lidar_motion/mask_refinement.hpp>
#include <riw/segmentation/motion_segmenter.hpp>

#include <deque>
#include <optional>
#include <vector>

namespace riw::lidar_motion {

struct StaticCheckConfig {
  ClusterShiftConfig shift;        // the fits: gates, iterations, inlier share
  size_t min_cluster_points = 60;  // a smaller cluster is not judged
  size_t min_fits = 2;             // neighbours, and every one of them must fit
  // m per frame: a fit within max_speed x |dt| of no shift stands still (0.8 m/s, 2.9 km/h, at
  // 10 Hz); the poses' error after ICP is a few cm.
  double max_speed = 0.08;
  // m: and within this whatever |dt| is. A car creeping at 0.3 m/s moves 3 cm a frame, inside
  // max_speed, but 0.3 m against the keyframe a second earlier (ContextNeighbours' far ones).
  double max_shift = 0.15;
  double min_observability = 0.08;  // smallest eigenvalue of horizontalNormalMoments
  // Larger than a car (footprint diagonal or height, m): judged by the see-through test instead.
  double max_object_extent = 7.5, max_object_height = 3.5;
  ScanMotionConfig see_through = LidarMotionSegmenterConfig::onlineMotionConfig();
  // A large structure's mask stays when at least this many of its points in the mask are seen
  // through by a neighbour, and this share of those with evidence (scan_motion.hpp's values).
  size_t min_seen_through = 10;
  double min_seen_through_share = 0.3;
  int camera = 2;  // KITTI camera of the masks
};

/// Whether `cluster` (indices into scan_t) stands still against `neighbours`: the fit from no
/// shift against t-1 and t+1 converges, every converged fit lies within
/// min(max_speed x |dt|, max_shift) (a far neighbour seen from elsewhere may not converge: it
/// is no evidence), at least config.min_fits converge, and the cluster's surfaces pin a
/// horizontal shift down in every direction.
bool standsStill(const PointCloud& scan_t, const std::vector<uint32_t>& cluster, const std::vector<NeighbourScan>& neighbours,
                 const StaticCheckConfig& config);

/// Whether the near neighbours (t-1 and t+1; their range image is built when not given) see
/// through `points` (indices into scan_t) of a structure larger than a car: at least
/// min_seen_through of them, and min_seen_through_share of those with evidence (a point counts
/// as seen through when one neighbour sees through it).
bool seenMoving(const PointCloud& scan_t, const std::vector<uint32_t>& points, const std::vector<NeighbourScan>& neighbours,
                const StaticCheckConfig& config);

/// Whether a cluster is larger than a car (footprint diagonal or height).
bool largerThanACar(const PointCloud& scan_t, const std::vector<uint32_t>& cluster, const StaticCheckConfig& config);

struct StaticCheckCounts {
  size_t judged = 0;   // masks with a cluster large enough, against enough neighbours
  size_t dropped = 0;  // of them, standing still (cars) or not seen through (larger structures)
  size_t structures = 0;  // of the judged, larger than a car

  StaticCheckCounts& operator+=(const StaticCheckCounts& o) {
    judged += o.judged, dropped += o.dropped, structures += o.structures;
    return *this;
  }
};

/// `masks` without the instances whose object (refineMasksWithScan's `objects`) stands still,
/// or, larger than a car, is not seen moving in the mask (its points projected with `calib`).
InstanceMasks dropStaticMasks(const InstanceMasks& masks, const MaskObjects& objects, const PointCloud& scan_t,
                              const KittiCalibration& calib, const std::vector<NeighbourScan>& neighbours,
                              const StaticCheckConfig& config = {}, StaticCheckCounts* counts = nullptr);

/// The neighbour scans of a segmentation context: t-1 and t+1 with their min-filtered range
/// images (the see-through test) and their poses refined by ICP as the lidar-motion segmenter
/// refines them (from the context's pose, else from the last motion this object estimated, else
/// by a search); and, when the context brings frame indices and world poses, the earlier calls'
/// scans nearest to t - 3, t - 6 and t - 10 (within 2 frames) at those world poses, as the
/// lidar-motion segmenter's far neighbours. One object serves one sequence.
class ContextNeighbours {
 public:
  ContextNeighbours();
  /// The context's neighbours, valid until the next call; empty without t-1 and t+1.
  const std::vector<NeighbourScan>& of(const SegmentationContext& ctx);

 private:
  struct Kept {
    size_t frame;
    PointCloud scan;
    SE3 T_world;
    LazyColumnIndex index{scan};
    Kept(size_t f, const PointCloud& s, const SE3& T) : frame(f), scan(s), T_world(T) {}
    Kept(const Kept&) = delete;  // index points at scan
    Kept& operator=(const Kept&) = delete;
  };
  LidarMotionSegmenterConfig config_;
  NeighbourImage previous_, next_;
  std::deque<LazyColumnIndex> indices_;
  std::optional<SE3> last_T_t_t1_;
  std::deque<Kept> kept_;  // earlier calls' scans at their world poses, oldest first
  std::vector<NeighbourScan> neighbours_;

  /// Adds the kept scans nearest to t - offset, then keeps scan t.
  void addFarNeighbours(const SegmentationContext& ctx);
};

}  // namespace riw::lidar_motion
