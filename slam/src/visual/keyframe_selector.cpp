#include <riw/slam/visual/keyframe_selector.hpp>

#include <cmath>

namespace riw::visual {

void KeyframeSelectorConfig::read(ConfigReader& section) {
  section.get("max_interval", max_interval, 0, 100000)
      .get("min_visible_ratio", min_visible_ratio, 0.0, 1.0)
      .get("min_inlier_ratio", min_inlier_ratio, 0.0, 1.0)
      .get("max_translation", max_translation, 0.0, 1e6)
      .get("max_rotation_deg", max_rotation_deg, 0.0, 180.0)
      .get("min_motion_interval", min_motion_interval, 1, 100000);
}

std::string keyframeReasonName(KeyframeReason reason) {
  switch (reason) {
    case KeyframeReason::kNone: return "none";
    case KeyframeReason::kTrackingFailed: return "tracking-failed";
    case KeyframeReason::kInterval: return "interval";
    case KeyframeReason::kVisibility: return "visibility";
    case KeyframeReason::kInliers: return "inliers";
    case KeyframeReason::kTranslation: return "translation";
    case KeyframeReason::kRotation: return "rotation";
  }
  return "none";
}

KeyframeDecision decideKeyframe(const KeyframeSelectorConfig& config, int frames_since_keyframe,
                                const TrackingResult& tracking) {
  auto yes = [](KeyframeReason r) { return KeyframeDecision{true, r}; };
  if (!tracking.ok) return yes(KeyframeReason::kTrackingFailed);
  if (config.max_interval > 0 && frames_since_keyframe >= config.max_interval) return yes(KeyframeReason::kInterval);
  if (tracking.stats.visible_ratio < config.min_visible_ratio) return yes(KeyframeReason::kVisibility);
  const double inlier_ratio =
      tracking.stats.visible ? static_cast<double>(tracking.stats.inliers) / static_cast<double>(tracking.stats.visible) : 0.0;
  if (inlier_ratio < config.min_inlier_ratio) return yes(KeyframeReason::kInliers);
  if (frames_since_keyframe < config.min_motion_interval) return {};
  if (tracking.T_cur_kf.translation().norm() > config.max_translation) return yes(KeyframeReason::kTranslation);
  const double deg = rotationAngle(tracking.T_cur_kf.rotation()) * 180.0 / M_PI;
  if (deg > config.max_rotation_deg) return yes(KeyframeReason::kRotation);
  return {};
}

KeyframeDecision KeyframeSelector::decide(const TrackingResult& tracking) {
  ++frames_since_;
  const KeyframeDecision d = decideKeyframe(config_, frames_since_, tracking);
  if (d.insert) frames_since_ = 0;
  return d;
}

}  // namespace riw::visual
