#pragma once
// Keyframe selection for the direct tracker: a new keyframe every N frames, when too few of
// the keyframe's points remain visible or inliers, or when the motion since the keyframe grows
// large (then the pattern approximation and the depth of the old keyframe degrade).
#include <riw/core/config.hpp>
#include <riw/slam/visual/direct_tracker.hpp>

#include <string>

namespace riw::visual {

struct KeyframeSelectorConfig {
  int max_interval = 5;            // frames since the keyframe (0 = no limit)
  double min_visible_ratio = 0.7;  // of the keyframe's points projecting into the image
  double min_inlier_ratio = 0.4;   // inlier points / visible points
  double max_translation = 1.5;    // m between keyframe and current frame
  double max_rotation_deg = 10.0;  // deg between keyframe and current frame
  /// Frames since the keyframe before translation or rotation may make a keyframe; tracking
  /// failure, visibility and inliers are never held back. 2 keeps keyframes at most every other
  /// frame at highway speed (2.2 m a frame), where every frame became one and LiDAR mapping ran
  /// on each: at lower speeds max_translation decides.
  int min_motion_interval = 2;

  void read(ConfigReader& section);
};

enum class KeyframeReason { kNone, kTrackingFailed, kInterval, kVisibility, kInliers, kTranslation, kRotation };
std::string keyframeReasonName(KeyframeReason reason);

struct KeyframeDecision {
  bool insert = false;
  KeyframeReason reason = KeyframeReason::kNone;
};

/// The decision for a frame tracked `frames_since_keyframe` frames after its keyframe (1 for
/// the frame right after it). The first matching reason is reported, in the enum's order.
KeyframeDecision decideKeyframe(const KeyframeSelectorConfig& config, int frames_since_keyframe,
                                const TrackingResult& tracking);

/// Counts frames since the last keyframe around decideKeyframe.
class KeyframeSelector {
 public:
  explicit KeyframeSelector(KeyframeSelectorConfig config = {}) : config_(config) {}
  /// Call once per tracked frame; a positive decision resets the count (the caller inserts).
  KeyframeDecision decide(const TrackingResult& tracking);
  /// Resets the count when a keyframe was inserted for another reason.
  void keyframeInserted() { frames_since_ = 0; }
  int framesSinceKeyframe() const { return frames_since_; }

 private:
  KeyframeSelectorConfig config_;
  int frames_since_ = 0;
};

}  // namespace riw::visual
