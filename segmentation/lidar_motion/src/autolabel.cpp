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

}  // namespace riw::lidar_motion
