// autolabel's tracking over both time directions (TwoWayTracker): a car the tests found in one
// frame only is labelled track_frames frames before and after it, a parked car beside it is not,
// what tracking adds does not carry on, and frames come out in order, each once.
#include <riw/core/error.hpp>
#include <riw/lidar_motion/autolabel.hpp>

#include <gtest/gtest.h>

#include "slam/box_scene.hpp"
#include "test_support.hpp"

namespace riw::lidar_motion {
namespace {

using slam::box_scene::Box;
using slam::box_scene::castScan;

const Eigen::Vector3f kSensorHeight(0.f, 0.f, 1.73f);
const Box kCar{{14.f, -1.f, 0.f}, {18.f, 1.f, 1.5f}};    // world frame; stands still
const Box kParked{{14.f, 4.f, 0.f}, {18.f, 6.f, 1.5f}};  // 3 m beside it

struct Frames {
  std::vector<PointCloud> scans;
  std::vector<SE3> poses;  // the ego car drives 0.5 m per frame along x
};

Frames drive(size_t n) {
  Frames f;
  for (size_t i = 0; i < n; ++i) {
    const float x = 0.5f * static_cast<float>(i);
    f.scans.push_back(castScan(x, {kCar, kParked}));
    f.poses.push_back(SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(x, 0, 0)));
  }
  return f;
}

bool on(const Box& b, const Eigen::Vector3f& p_sensor, size_t frame) {
  return b.contains(p_sensor + kSensorHeight + Eigen::Vector3f(0.5f * static_cast<float>(frame), 0.f, 0.f), 0.05f);
}

/// What the tests would have said: the car's points moving in `frames`, nothing elsewhere.
ScanMotion testsFound(const PointCloud& scan, size_t t, const std::vector<size_t>& frames) {
  ScanMotion m;
  m.moving.assign(scan.size(), 0);
  if (std::find(frames.begin(), frames.end(), t) == frames.end()) return m;
  std::vector<uint32_t>& cluster = m.clusters.emplace_back();
  for (uint32_t i = 0; i < scan.size(); ++i)
    if (on(kCar, scan.xyz[i], t)) cluster.push_back(i), m.moving[i] = 1;
  m.scores.push_back(0.5f);
  m.tracked.push_back(0);
  return m;
}

struct Counts {
  size_t on_car = 0, car = 0, on_parked = 0, flagged = 0;
};

Counts count(const TwoWayTracker::Frame& f) {
  Counts c;
  for (size_t i = 0; i < f.scan.size(); ++i) {
    const bool car = on(kCar, f.scan.xyz[i], f.index);
    c.car += car;
    c.flagged += f.motion.moving[i];
    c.on_car += car && f.motion.moving[i];
    c.on_parked += on(kParked, f.scan.xyz[i], f.index) && f.motion.moving[i];
  }
  return c;
}

std::vector<TwoWayTracker::Frame> runTracker(const Frames& f, const std::vector<size_t>& found, int track_frames) {
  TwoWayTracker tracker(AutolabelConfig::votingMotionConfig(), track_frames);
  std::vector<TwoWayTracker::Frame> out;
  for (size_t t = 0; t < f.scans.size(); ++t)
    for (auto& done : tracker.push({t, f.scans[t], testsFound(f.scans[t], t, found)}, f.poses[t]))
      out.push_back(std::move(done));
  for (auto& done : tracker.finish()) out.push_back(std::move(done));
  return out;
}

TEST(TwoWayTracker, LabelsACarTrackFramesBeforeAndAfterTheFrameItWasFoundIn) {
  const Frames f = drive(12);
  const std::vector<TwoWayTracker::Frame> out = runTracker(f, {5}, 3);
  ASSERT_EQ(out.size(), 12u);
  for (size_t t = 0; t < out.size(); ++t) {
    ASSERT_EQ(out[t].index, t);
    ASSERT_EQ(out[t].scan.size(), f.scans[t].size()) << t;
    const Counts c = count(out[t]);
    ASSERT_GT(c.car, 100u) << t;
    EXPECT_EQ(c.on_parked, 0u) << t;
    EXPECT_EQ(c.flagged, c.on_car) << t;
    if (t >= 2 && t <= 8) {
      // Frames 2-4 from the future: online tracking cannot. Its lowest points are ground to the
      // clustering (about a fifth of the box's points).
      EXPECT_GE(c.on_car, t == 5 ? c.car : c.car * 3 / 4) << t;
      EXPECT_EQ(out[t].motion.clusters.size(), 1u) << t;
      EXPECT_EQ(out[t].motion.tracked.at(0), t == 5 ? 0 : 1) << t;
    } else {
      EXPECT_EQ(c.flagged, 0u) << t;  // tracked frames do not carry on themselves
    }
  }
}

TEST(TwoWayTracker, AtTheSequencesEndsAndWithoutTracking) {
  const Frames f = drive(5);
  // Found in the first frame and the last: the frames between take both.
  const std::vector<TwoWayTracker::Frame> both = runTracker(f, {0, 4}, 3);
  ASSERT_EQ(both.size(), 5u);
  for (const auto& frame : both) EXPECT_GE(count(frame).on_car, count(frame).car * 3 / 4) << frame.index;
  // track_frames 0: the tests' result unchanged, each frame out as soon as it is in.
  TwoWayTracker none(AutolabelConfig::votingMotionConfig(), 0);
  for (size_t t = 0; t < f.scans.size(); ++t) {
    const auto out = none.push({t, f.scans[t], testsFound(f.scans[t], t, {2})}, f.poses[t]);
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(count(out[0]).flagged, t == 2 ? count(out[0]).car : 0u) << t;
  }
  EXPECT_TRUE(none.finish().empty());
}

TEST(TwoWayTracker, FramesMustComeInOrder) {
  const Frames f = drive(3);
  TwoWayTracker tracker(AutolabelConfig::votingMotionConfig(), 3);
  tracker.push({0, f.scans[0], testsFound(f.scans[0], 0, {})}, f.poses[0]);
  EXPECT_NE(test::errorOf([&] { tracker.push({2, f.scans[2], testsFound(f.scans[2], 2, {})}, f.poses[2]); })
                .find("frame 2 after frame 0"),
            std::string::npos);
}

}  // namespace
}  // namespace riw::lidar_motion
