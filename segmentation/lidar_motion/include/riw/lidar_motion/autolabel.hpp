#pragma once
// Offline moving-object labels for a whole sequence (`riwslam autolabel`): each scan is tested
// against neighbours on both sides in time at known poses, the map cleaning's visibility test
// (visibility_check.hpp) applied scan to scan. Far neighbours are what online two-scan tests
// lack: a car that keeps its distance to the ego car looks static from t+1, but a second later
// the ego car has driven through where the car was, and sees through that place.
#include <riw/lidar_motion/scan_motion.hpp>

#include <functional>
#include <vector>

namespace riw::lidar_motion {

struct AutolabelConfig {
  ScanMotionConfig motion = votingMotionConfig();
  std::vector<int> offsets = {1, 2, 3, 5, 8, 12};  // frames; each in both directions

  /// The scan-motion settings for many neighbours: two see-through votes that are at least a
  /// third of the votes cast.
  static ScanMotionConfig votingMotionConfig();
};

/// Moving points of frame t from the frames t +- offsets that exist (0 .. frames-1).
/// `scan(i)` gives frame i's scan (sensor frame), `poses_velo` T_world_velo of every frame.
/// Throws riw::Error when poses_velo has another length than `frames`.
ScanMotion labelFrame(size_t t, size_t frames, const std::function<const PointCloud&(size_t)>& scan,
                      const std::vector<SE3>& poses_velo, const AutolabelConfig& config = {});

/// The frames labelFrame(t) reads (sorted, t included), to keep a sliding window of scans.
std::vector<size_t> framesUsedBy(size_t t, size_t frames, const AutolabelConfig& config);

}  // namespace riw::lidar_motion
