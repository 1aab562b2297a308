#include <riw/slam/pipeline/keyframe_queue.hpp>

namespace riw::slam {

bool KeyframeQueue::mayInsertKeyframe() const {
  if (queue_.empty()) return true;
  return !policy_.wait_for_masks && queue_.back().tracker_id.has_value();
}

size_t KeyframeQueue::promote(MaskNeed need, MaskSource* masks, StageTimings& timings, const Promote& promote) {
  size_t promoted = 0;
  auto promoteFront = [&](const SegmentationResult* result) {
    promote(queue_.front(), result);
    queue_.pop_front();
    ++promoted;
  };
  for (bool first = true; !queue_.empty() && (first || need == MaskNeed::kNow); first = false) {
    PendingKeyframe& p = queue_.front();
    if (!masks) {
      promoteFront(nullptr);
      continue;
    }
    if (!p.submitted) break;
    std::optional<SegmentationResult> res;
    if (!policy_.deterministic) res = masks->poll(p.frame);
    if (need == MaskNeed::kIfReady && policy_.wait_for_masks && p.waited >= policy_.max_segmentation_lag)
      need = MaskNeed::kNeeded;
    if (!res && need != MaskNeed::kIfReady) {
      ScopedStage s(timings, "segmentation_wait");
      if (need == MaskNeed::kNow || policy_.wait_for_masks) res = masks->wait(p.frame);
      else res = masks->waitFor(p.frame, policy_.max_mask_wait_ms);
    }
    if (!res && !policy_.wait_for_masks && need != MaskNeed::kNow && p.waited >= policy_.max_mask_lag) {
      // kAsync: LiDAR refinement (what keeps the trajectory right) must not wait for slow masks.
      masks->cancel(p.frame);
      p.masks_late = true;
      promoteFront(nullptr);
      continue;
    }
    if (!res) break;
    promoteFront(&*res);
  }
  return promoted;
}

}  // namespace riw::slam
