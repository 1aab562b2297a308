#pragma once
// The pipeline's trajectory as a graph of keyframes (DV-LOAM, Sec. III): keyframes hold absolute
// poses T_world_velo refined by the LiDAR scan-to-map optimisation; every other frame hangs off a
// keyframe by the relative pose the visual tracker measured, so a keyframe's refinement moves
// the frames tracked against it with it. A keyframe may itself hang off an older keyframe until
// it is refined (kAsync: it became the tracking reference before its masks came).
#include <riw/core/se3.hpp>

#include <cstddef>
#include <map>
#include <optional>
#include <vector>

namespace riw::slam {

class KeyframePoseGraph {
 public:
  /// Appends a frame to the trajectory's order (poses() follows it); its pose comes later.
  void addFrame(size_t frame) { order_.push_back(frame); }
  /// Gives `frame` an absolute pose and makes it a keyframe (its relative pose, if any, is dropped).
  void setKeyframePose(size_t frame, const SE3& T_world_velo);
  /// Hangs `frame` off `keyframe` so that its world pose is T_world_velo now.
  void attach(size_t frame, size_t keyframe, const SE3& T_world_velo);

  /// The LiDAR refined keyframe k to T_world_velo: frames after k tracked against k's own
  /// reference are re-expressed relative to k first (they follow k's refinement instead of
  /// jumping), then k becomes absolute. Returns the world correction T_new * T_old^-1 that moves
  /// everything hanging off k.
  SE3 refineKeyframe(size_t k, const SE3& T_world_velo);

  bool hasPose(size_t frame) const { return keyframes_.count(frame) || relations_.count(frame); }
  bool isKeyframe(size_t frame) const { return keyframes_.count(frame) > 0; }
  /// T_world_velo of a frame with a pose (throws riw::Error otherwise).
  SE3 pose(size_t frame) const;
  /// Poses in frame order.
  std::vector<SE3> poses() const;
  const std::vector<size_t>& frameOrder() const { return order_; }
  size_t numFrames() const { return order_.size(); }
  /// The frame before `frame` in frame order, if any.
  std::optional<size_t> previousFrame(size_t frame) const;
  /// The newest frame with a pose (the frame being processed may not have one yet).
  size_t latestPosedFrame() const;

  /// Per-frame motion between the last two keyframes before `frame`, exp(log(T_k1^-1 T_k2) /
  /// (k2 - k1)), and the later of them (k2).
  struct Velocity {
    SE3 per_frame;
    size_t keyframe = 0;
  };
  std::optional<Velocity> keyframeVelocity(size_t before_frame) const;
  /// keyframeVelocity over all keyframes.
  std::optional<SE3> lastVelocity() const;
  /// Constant-velocity prediction of `frame` from the last two keyframes before it:
  /// T_k2 exp(log(v) (frame - k2)).
  std::optional<SE3> predict(size_t frame) const;

 private:
  struct Relation {
    size_t keyframe = 0;
    SE3 T_kf_cur;  // velodyne frame of the keyframe -> of this frame
  };
  std::map<size_t, SE3> keyframes_;       // frame -> T_world_velo
  std::map<size_t, Relation> relations_;  // frame -> relation (non-keyframes)
  std::vector<size_t> order_;
};

}  // namespace riw::slam
