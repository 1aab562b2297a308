#include <riw/slam/visual/motion_model.hpp>

namespace riw::visual {

void ConstantVelocityModel::update(const SE3& T_world_cam) {
  prev_ = last_;
  last_ = T_world_cam;
}

void ConstantVelocityModel::correctLatest(const SE3& T_world_cam) { last_ = T_world_cam; }

void ConstantVelocityModel::transform(const SE3& correction) {
  if (last_) last_ = correction * *last_;
  if (prev_) prev_ = correction * *prev_;
}

void ConstantVelocityModel::reset() {
  last_.reset();
  prev_.reset();
}

SE3 ConstantVelocityModel::velocity() const {
  if (!last_ || !prev_) return SE3();
  return prev_->inverse() * *last_;
}

SE3 ConstantVelocityModel::predict() const {
  if (!last_) return SE3();
  return *last_ * velocity();
}

}  // namespace riw::visual
