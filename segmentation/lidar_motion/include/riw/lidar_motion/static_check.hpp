#pragma once
// Masks of objects that the scans show standing still. A network that sees one image pair at a
// time marks parked cars as moving (kitti-mini 05: about one false instance a frame), and a mask
// cut to its car (mask_refinement.hpp) keeps a real car, moving or not. The neighbour scans
// decide: the car's cluster is registered to each neighbour's points around it from no shift
// (cluster_shift.hpp's translation-only ICP), at poses that ICP refined. A parked car fits in
// place against both t-1 and t+1; a moving one fits shifted, or not at all. Only positive
// evidence drops a mask: a cluster too small, or one whose surfaces do not pin a shift down in
// every horizontal direction (a car's flank alone slides along itself), keeps it.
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
  double min_observability = 0.08;  // smallest eigenvalue of horizontalNormalMoments
};

/// Whether `cluster` (indices into scan_t) stands still against `neighbours` (at least
/// config.min_fits): every fit from no shift converges within max_speed x |dt|, and the
/// cluster's surfaces pin a horizontal shift down in every direction.
bool standsStill(const PointCloud& scan_t, const std::vector<uint32_t>& cluster, const std::vector<NeighbourScan>& neighbours,
                 const StaticCheckConfig& config);

struct StaticCheckCounts {
  size_t judged = 0;   // masks with a cluster large enough, against enough neighbours
  size_t dropped = 0;  // of them, standing still

  StaticCheckCounts& operator+=(const StaticCheckCounts& o) {
    judged += o.judged, dropped += o.dropped;
    return *this;
  }
};

/// `masks` without the instances whose object (refineMasksWithScan's `objects`) stands still.
InstanceMasks dropStaticMasks(const InstanceMasks& masks, const MaskObjects& objects, const PointCloud& scan_t,
                              const std::vector<NeighbourScan>& neighbours, const StaticCheckConfig& config = {},
                              StaticCheckCounts* counts = nullptr);

/// The neighbour scans of a segmentation context (t-1 and t+1) with their poses refined by ICP
/// as the lidar-motion segmenter refines them: from the context's pose, else from the last
/// motion this object estimated, else by a search. One object serves one sequence.
class ContextNeighbours {
 public:
  ContextNeighbours();
  /// The context's neighbours (dt -1 and +1), valid until the next call; empty without any.
  const std::vector<NeighbourScan>& of(const SegmentationContext& ctx);

 private:
  LidarMotionSegmenterConfig config_;
  NeighbourImage previous_, next_;
  std::deque<LazyColumnIndex> indices_;
  std::optional<SE3> last_T_t_t1_;
  std::vector<NeighbourScan> neighbours_;
};

}  // namespace riw::lidar_motion
