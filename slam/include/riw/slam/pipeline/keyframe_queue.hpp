#pragma once
// Keyframes waiting for their moving-object masks (DV-LOAM/RiWNet segment keyframes in a worker
// thread). A keyframe is LiDAR-refined, enters the map and becomes the masked tracking reference
// only once its masks are there; meanwhile frames are tracked against the last masked keyframe.
// The queue decides, per the segmentation policy, when a keyframe's masks are waited for and when
// it is refined without them (kAsync: late masks must not stall the LiDAR refinement).
#include <riw/core/point_cloud.hpp>
#include <riw/core/timing.hpp>
#include <riw/slam/pipeline/async_segmenter.hpp>

#include <opencv2/core.hpp>

#include <deque>
#include <functional>
#include <memory>
#include <optional>

namespace riw::slam {

struct PendingKeyframe {
  size_t frame = 0;
  cv::Mat image, gt_mask;
  std::shared_ptr<PointCloud> scan;
  // The previous frame's scan and pose in this keyframe's frame, for a segmenter that needs them.
  std::shared_ptr<const PointCloud> previous_scan;
  std::optional<SE3> T_t_tm1;
  std::optional<SE3> T_world_velo;     // its tracked pose, for a segmenter that keeps earlier keyframes
  std::optional<size_t> tracker_id;   // set when the keyframe entered the tracker before its masks
  bool tracked_before_masks = false;  // ... because the reference grew poor (kAsync), not as frame 0
  bool masks_late = false;            // kAsync: refined without masks after max_mask_lag frames
  bool tracking_failed = false;       // the keyframe's own tracking failed
  bool submitted = false;             // its segmentation request was sent (it needs frame t+1)
  // Frames t+1, ... held until segmentation_lookahead of them are in (a segmenter that needs
  // neighbour scans and a lookahead above 1).
  struct Following {
    cv::Mat image;
    std::shared_ptr<const PointCloud> scan;
  };
  std::vector<Following> following;
  int waited = 0;                     // frames tracked since it was submitted
};

/// How much the oldest keyframe's masks are wanted: if ready (kWait: a keyframe
/// max_segmentation_lag frames old is needed), needed (tracking waits: kWait until they come,
/// kAsync at most max_mask_wait_ms), now (finish, or masks that must be waited for in full).
enum class MaskNeed { kIfReady, kNeeded, kNow };

struct KeyframeQueuePolicy {
  bool wait_for_masks = true;   // kWait or deterministic masks; false: kAsync
  bool deterministic = false;   // masks taken exactly max_segmentation_lag frames late, never polled
  int max_segmentation_lag = 2;
  double max_mask_wait_ms = 20.0;
  int max_mask_lag = 5;
};

class KeyframeQueue {
 public:
  explicit KeyframeQueue(KeyframeQueuePolicy policy) : policy_(policy) {}

  void push(PendingKeyframe keyframe) { queue_.push_back(std::move(keyframe)); }
  bool empty() const { return queue_.empty(); }
  size_t size() const { return queue_.size(); }
  PendingKeyframe& front() { return queue_.front(); }
  PendingKeyframe& back() { return queue_.back(); }
  const PendingKeyframe& back() const { return queue_.back(); }
  std::deque<PendingKeyframe>::iterator begin() { return queue_.begin(); }
  std::deque<PendingKeyframe>::iterator end() { return queue_.end(); }
  std::deque<PendingKeyframe>::const_iterator begin() const { return queue_.begin(); }
  std::deque<PendingKeyframe>::const_iterator end() const { return queue_.end(); }

  /// kWait: not while a keyframe waits for its masks. kAsync: also when the newest waiting one
  /// already is the tracking reference (its masks are late: tracking must not fall behind).
  bool mayInsertKeyframe() const;

  /// Called with the keyframe to promote (still at the front of the queue) and its masks (null:
  /// refined without masks).
  using Promote = std::function<void(PendingKeyframe&, const SegmentationResult*)>;

  /// Promotes waiting keyframes, oldest first, whose masks are ready or, as `need` says, waited
  /// for; one per call but for kNow: a backlog (skipped keyframes answer at once) is refined over
  /// the next frames instead of stalling one. Without a mask source every keyframe is promoted
  /// unmasked. Waits are timed as "segmentation_wait". Returns how many were promoted.
  size_t promote(MaskNeed need, MaskSource* masks, StageTimings& timings, const Promote& promote);

 private:
  KeyframeQueuePolicy policy_;
  std::deque<PendingKeyframe> queue_;
};

}  // namespace riw::slam
