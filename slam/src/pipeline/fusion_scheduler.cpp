#include <riw/slam/pipeline/fusion_scheduler.hpp>

#include <algorithm>

namespace riw::slam {

FusionAction FusionScheduler::decide(const SE3& T_world_velo, bool masked) {
  auto distance = [&](const std::optional<SE3>& last) {
    return last ? (last->translation() - T_world_velo.translation()).norm() : 1e300;
  };
  const bool fuse_now = masked && distance(last_fused_) >= fusion_min_distance_;
  const bool visibility_only =
      !fuse_now && visibility_ && std::min(distance(last_fused_), distance(last_visibility_)) >= visibility_min_distance_;
  if (fuse_now) {
    last_fused_ = T_world_velo;
    return FusionAction::kFuse;
  }
  if (visibility_only) {
    last_visibility_ = T_world_velo;
    return FusionAction::kVisibilityOnly;
  }
  return FusionAction::kSkip;
}

}  // namespace riw::slam
