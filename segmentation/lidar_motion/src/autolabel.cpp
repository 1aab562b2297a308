#include <riw/core/error.hpp>
#include <riw/lidar_motion/autolabel.hpp>

#include <algorithm>

namespace riw::lidar_motion {

ScanMotionConfig AutolabelConfig::votingMotionConfig() {
  ScanMotionConfig c;
  c.min_see_through_votes = 2;
  c.min_vote_share = 0.3;
  c.shift_test = true;
  return c;
}

std::vector<size_t> framesUsedBy(size_t t, size_t frames, const AutolabelConfig& config) {
  std::vector<size_t> used{t};
  for (int offset : config.offsets) {
    if (offset <= 0) continue;
    const size_t k = static_cast<size_t>(offset);
    if (t >= k) used.push_back(t - k);
    if (t + k < frames) used.push_back(t + k);
  }
  std::sort(used.begin(), used.end());
  used.erase(std::unique(used.begin(), used.end()), used.end());
  return used;
}

ScanMotion labelFrame(size_t t, size_t frames, const std::function<const PointCloud&(size_t)>& scan,
                      const std::vector<SE3>& poses_velo, const AutolabelConfig& config) {
  if (poses_velo.size() != frames)
    throw Error("autolabel: " + std::to_string(poses_velo.size()) + " poses for " + std::to_string(frames) + " frames");
  if (t >= frames) throw Error("autolabel: frame " + std::to_string(t) + " of " + std::to_string(frames));
  std::vector<NeighbourScan> neighbours;
  for (size_t k : framesUsedBy(t, frames, config))
    if (k != t)
      neighbours.push_back({&scan(k), poses_velo[k].inverse() * poses_velo[t], static_cast<double>(k) - static_cast<double>(t)});
  return detectMovingClusters(scan(t), neighbours, config.motion);
}

std::vector<TwoWayTracker::Frame> TwoWayTracker::push(Frame frame, const SE3& T_world_velo) {
  if (!held_.empty() && frame.index != held_.back().frame.index + 1)
    throw Error("autolabel: frame " + std::to_string(frame.index) + " after frame " + std::to_string(held_.back().frame.index));
  Held h{std::move(frame), T_world_velo, {}, false};
  const Eigen::Matrix3f R = T_world_velo.rotation().cast<float>();
  const Eigen::Vector3f shift = T_world_velo.translation().cast<float>();
  for (size_t c = 0; c < h.frame.motion.clusters.size(); ++c)
    if (!h.frame.motion.tracked[c])
      for (uint32_t i : h.frame.motion.clusters[c]) h.moving_world.push_back(R * h.frame.scan.xyz[i] + shift);
  held_.push_back(std::move(h));
  std::vector<Frame> out;
  // The first frame not final yet has its k successors in: finalise it.
  for (size_t k = 0; k < held_.size(); ++k)
    if (!held_[k].final && held_.size() - 1 - k >= track_frames_) out.push_back(finalise(k));
  // Keep the k frames before the next one to finalise.
  size_t first_open = 0;
  while (first_open < held_.size() && held_[first_open].final) ++first_open;
  while (first_open > track_frames_) held_.pop_front(), --first_open;
  return out;
}

std::vector<TwoWayTracker::Frame> TwoWayTracker::finish() {
  std::vector<Frame> out;
  for (size_t k = 0; k < held_.size(); ++k)
    if (!held_[k].final) out.push_back(finalise(k));
  held_.clear();
  return out;
}

TwoWayTracker::Frame TwoWayTracker::finalise(size_t k) {
  Held& self = held_[k];
  const SE3 T_t_world = self.T_world.inverse();
  const Eigen::Matrix3f R = T_t_world.rotation().cast<float>();
  const Eigen::Vector3f shift = T_t_world.translation().cast<float>();
  std::vector<Eigen::Vector3f> nearby;
  for (size_t j = 0; j < held_.size(); ++j) {
    const size_t gap = j > k ? j - k : k - j;
    if (j == k || gap > track_frames_) continue;
    for (const Eigen::Vector3f& p : held_[j].moving_world) nearby.push_back(R * p + shift);
  }
  if (track_frames_ > 0) addTrackedClusters(self.frame.scan, nearby, config_, self.frame.motion);
  self.final = true;
  // The scan and labels leave (the index stays, for push's order check); the tests' moving
  // points stay for the frames after it.
  return std::move(self.frame);
}

}  // namespace riw::lidar_motion
