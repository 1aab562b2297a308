#include <riw/core/error.hpp>
#include <riw/slam/pipeline/keyframe_pose_graph.hpp>

#include <algorithm>
#include <limits>
#include <string>

namespace riw::slam {

void KeyframePoseGraph::setKeyframePose(size_t frame, const SE3& T_world_velo) {
  keyframes_[frame] = T_world_velo;
  relations_.erase(frame);
}

void KeyframePoseGraph::attach(size_t frame, size_t keyframe, const SE3& T_world_velo) {
  if (frame == keyframe) throw Error("pose graph: frame " + std::to_string(frame) + " attached to itself");
  keyframes_.erase(frame);
  relations_[frame] = Relation{keyframe, pose(keyframe).inverse() * T_world_velo};
}

SE3 KeyframePoseGraph::refineKeyframe(size_t k, const SE3& T_world_velo) {
  const SE3 old_pose = pose(k);
  if (const auto rk = relations_.find(k); rk != relations_.end()) {
    const size_t reference = rk->second.keyframe;
    const SE3 old_k_inv = old_pose.inverse();
    for (auto& [j, rel] : relations_)
      if (j > k && rel.keyframe == reference) rel = Relation{k, old_k_inv * pose(j)};
  }
  setKeyframePose(k, T_world_velo);
  return T_world_velo * old_pose.inverse();
}

SE3 KeyframePoseGraph::pose(size_t frame) const {
  // Walk up to the absolute keyframe, then compose downwards: (T_root T_a) T_b, the order in
  // which the chain's poses were built, so results do not depend on how deep the chain is.
  std::vector<const Relation*> chain;
  size_t f = frame;
  for (auto k = keyframes_.find(f); k == keyframes_.end(); k = keyframes_.find(f)) {
    const auto r = relations_.find(f);
    if (r == relations_.end()) throw Error("pose graph: frame " + std::to_string(f) + " has no pose");
    if (chain.size() > relations_.size()) throw Error("pose graph: a cycle through frame " + std::to_string(frame));
    chain.push_back(&r->second);
    f = r->second.keyframe;
  }
  SE3 T = keyframes_.at(f);
  for (auto it = chain.rbegin(); it != chain.rend(); ++it) T = T * (*it)->T_kf_cur;
  return T;
}

std::vector<SE3> KeyframePoseGraph::poses() const {
  std::vector<SE3> out;
  out.reserve(order_.size());
  for (size_t f : order_) out.push_back(pose(f));
  return out;
}

std::optional<size_t> KeyframePoseGraph::previousFrame(size_t frame) const {
  const auto it = std::find(order_.begin(), order_.end(), frame);
  if (it == order_.end() || it == order_.begin()) return std::nullopt;
  return *std::prev(it);
}

size_t KeyframePoseGraph::latestPosedFrame() const {
  for (auto it = order_.rbegin(); it != order_.rend(); ++it)
    if (hasPose(*it)) return *it;
  throw Error("pose graph: no frame has a pose yet");
}

std::optional<KeyframePoseGraph::Velocity> KeyframePoseGraph::keyframeVelocity(size_t before_frame) const {
  const auto it = keyframes_.lower_bound(before_frame);
  if (it == keyframes_.begin()) return std::nullopt;
  const auto k2 = std::prev(it);
  if (k2 == keyframes_.begin()) return std::nullopt;
  const auto k1 = std::prev(k2);
  const double gap = static_cast<double>(k2->first - k1->first);
  return Velocity{SE3::exp((k1->second.inverse() * k2->second).log() / gap), k2->first};
}

std::optional<SE3> KeyframePoseGraph::lastVelocity() const {
  const auto v = keyframeVelocity(std::numeric_limits<size_t>::max());
  return v ? std::optional<SE3>(v->per_frame) : std::nullopt;
}

std::optional<SE3> KeyframePoseGraph::predict(size_t frame) const {
  const auto v = keyframeVelocity(frame);
  if (!v) return std::nullopt;
  return keyframes_.at(v->keyframe) * SE3::exp(v->per_frame.log() * static_cast<double>(frame - v->keyframe));
}

}  // namespace riw::slam
