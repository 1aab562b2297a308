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
  void reset();
  bool empty() const { return !last_; }
  /// Prediction for the next frame: identity with no pose, the last pose with one.
  SE3 predict() const;
  /// The last frame-to-frame motion T_prev_last (identity with fewer than two poses).
  SE3 velocity() const;
  std::optional<SE3> latest() const { return last_; }

 private:
  std::optional<SE3> last_, prev_;
};

}  // namespace riw::visual
