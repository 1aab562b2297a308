#pragma once
// Offline moving-object labels for a whole sequence (`riwslam autolabel`): each scan is tested
// against neighbours on both sides in time at known poses, the map cleaning's visibility test
// (visibility_check.hpp) applied scan to scan. Far neighbours are what online two-scan tests
// lack: a car that keeps its distance to the ego car looks static from t+1, but a second later
// the ego car has driven through where the car was, and sees through that place.
#include <riw/lidar_motion/scan_motion.hpp>

#include <algorithm>
#include <deque>
#include <functional>
#include <vector>

namespace riw::lidar_motion {

struct AutolabelConfig {
  ScanMotionConfig motion = votingMotionConfig();
  std::vector<int> offsets = {1, 2, 3, 5, 8, 12};  // frames; each in both directions
  // Tracking in both time directions (TwoWayTracker): frame t also takes the movable-sized
  // clusters that carry on what the tests found in frames t-k .. t+k. 0: none.
  int track_frames = 3;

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

/// Offline tracking over both time directions. Frames go in in order with their test results
/// (labelFrame) and come out, in order, once the track_frames frames after them are in, with
/// addTrackedClusters applied against the tests' moving points of frames t-k .. t+k at the
/// sequence's poses. What tracking adds is not passed on (no chains: a static cluster flagged
/// once spreads at most k frames).
class TwoWayTracker {
 public:
  struct Frame {
    size_t index = 0;
    PointCloud scan;
    ScanMotion motion;
  };

  TwoWayTracker(const ScanMotionConfig& config, int track_frames) : config_(config), track_frames_(std::max(0, track_frames)) {}

  /// Frame t (the one after the previous push), its T_world_velo and its test result; returns
  /// the frames that became final.
  std::vector<Frame> push(Frame frame, const SE3& T_world_velo);
  /// The frames still held, final (the end of the sequence).
  std::vector<Frame> finish();

 private:
  struct Held {
    Frame frame;
    SE3 T_world;
    std::vector<Eigen::Vector3f> moving_world;  // found by the tests, world frame
    bool final = false;
  };
  Frame finalise(size_t k);

  ScanMotionConfig config_;
  size_t track_frames_;
  std::deque<Held> held_;  // frames t-k .. t+k around the next one to finalise
};

}  // namespace riw::lidar_motion
