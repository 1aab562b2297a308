#pragma once
// Constant-velocity motion model: the next pose repeats the last frame-to-frame motion,
// T_world_next = T_world_last * (T_world_prev^-1 * T_world_last).
#include <riw/core/se3.hpp>

#include <optional>

namespace riw::visual {

class ConstantVelocityModel {
 public:
  /// Appends the newest pose (T_world_cam).
  void update(const SE3& T_world_cam);
  /// Replaces the newest pose (e.g. after a LiDAR refinement); the velocity follows it.
  void correctLatest(const SE3& T_world_cam);
  /// Applies a world-frame correction to the poses held (T <- correction * T); the velocity,
  /// a relative motion, is unchanged.
  void transform(const SE3& correction);
  void reset();
  bool empty() const { return !last_; }
  bool hasVelocity() const { return last_ && prev_; }
  /// Prediction for the next frame: identity with no pose, the last pose with one.
  SE3 predict() const;
  /// The last frame-to-frame motion T_prev_last (identity with fewer than two poses).
  SE3 velocity() const;
  std::optional<SE3> latest() const { return last_; }

 private:
  std::optional<SE3> last_, prev_;
};

}  // namespace riw::visual
