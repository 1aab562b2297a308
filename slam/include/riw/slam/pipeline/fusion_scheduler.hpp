#pragma once
// Which refined keyframes go into the map. OctoMap insertion is the pipeline's most expensive
// background step (about 1 s for a full scan at 0.2 m), so only keyframes at least
// fusion_min_distance apart are fused: their cleaned scan into the OctoMap, the raw scan's range
// image for the visibility check, the raw scan to the scan sink. Of the keyframes between, one
// every visibility_min_distance adds only its range image, which the visibility check needs
// densely (a moving car is seen through from close behind it). A keyframe without masks from its
// segmenter (kAsync: skipped or late) is never fused: its moving cars would enter the map.
#include <riw/core/se3.hpp>

#include <optional>

namespace riw::slam {

enum class FusionAction { kSkip, kFuse, kVisibilityOnly };

class FusionScheduler {
 public:
  /// visibility: whether a map (and thus range images) is kept at all; without one only kFuse
  /// (for the scan sink) or kSkip are returned.
  FusionScheduler(double fusion_min_distance, double visibility_min_distance, bool visibility)
      : fusion_min_distance_(fusion_min_distance),
        visibility_min_distance_(visibility_min_distance),
        visibility_(visibility) {}

  /// Decides for the keyframe at T_world_velo and remembers it as the last fused (or last
  /// visibility-only) keyframe accordingly.
  FusionAction decide(const SE3& T_world_velo, bool masked);

 private:
  double fusion_min_distance_, visibility_min_distance_;
  bool visibility_;
  std::optional<SE3> last_fused_, last_visibility_;
};

}  // namespace riw::slam
