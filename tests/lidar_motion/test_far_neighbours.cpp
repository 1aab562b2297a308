// The lidar-motion segmenter's far neighbours on constructed sequences (the box caster): earlier
// keyframes it keeps find a car that creeps too slowly for the two-scan test, at the caller's
// world poses and with its own chained estimates alike; a parked car beside the road stays
// static; frames that go back start afresh; the options that control them.
#include <riw/core/error.hpp>
#include <riw/lidar_motion/lidar_motion_segmenter.hpp>

#include <gtest/gtest.h>

#include "slam/box_scene.hpp"
#include "test_support.hpp"

namespace riw::lidar_motion {
namespace {

using slam::box_scene::Box;
using slam::box_scene::castScan;
using slam::box_scene::poseAt;

constexpr size_t kFrames = 14;
const Eigen::Vector3f kSensorHeight(0.f, 0.f, 1.73f);

/// The ego car drives 1 m per frame; a car ahead creeps at 0.2 m per frame (less than the
/// see-through margin between two scans, 2.4 m over 12 frames); a car parks beside the road.
Box creepingCar(size_t i, size_t stops_at = SIZE_MAX) {
  const float x = 20.f + 0.2f * static_cast<float>(std::min(i, stops_at));
  return Box{{x, -1.f, 0.f}, {x + 4.f, 1.f, 1.5f}};
}
const Box kParkedCar{{14.f, 3.5f, 0.f}, {18.f, 5.5f, 1.5f}};

struct Sequence {
  std::vector<PointCloud> scans;
  size_t stops_at;
  explicit Sequence(bool with_street, size_t car_stops_at = SIZE_MAX) : stops_at(car_stops_at) {
    for (size_t i = 0; i < kFrames; ++i) {
      std::vector<Box> boxes = with_street ? slam::box_scene::street() : std::vector<Box>{};
      boxes.push_back(creepingCar(i, stops_at));
      boxes.push_back(kParkedCar);
      scans.push_back(castScan(static_cast<float>(i), boxes));
    }
  }
  /// Frame t's context: its neighbours, and with `poses` the true relative and world poses.
  SegmentationContext context(size_t t, bool poses) const {
    SegmentationContext ctx;
    ctx.scan = &scans[t];
    ctx.frame = t;
    if (t > 0) ctx.previous_scan = &scans[t - 1];
    if (t + 1 < kFrames) ctx.next_scan = &scans[t + 1];
    if (poses) {
      const float x = static_cast<float>(t);
      ctx.T_world_t = poseAt(x);
      if (t > 0) ctx.T_t_tm1 = poseAt(x).inverse() * poseAt(x - 1.f);
      if (t + 1 < kFrames) ctx.T_t_t1 = poseAt(x).inverse() * poseAt(x + 1.f);
    }
    return ctx;
  }
};

struct Counts {
  size_t flagged = 0, on_creeping = 0, on_parked = 0;
};

Counts count(const PointCloud& scan, size_t t, const InstanceMasks& m, size_t stops_at = SIZE_MAX) {
  Counts c;
  const Eigen::Vector3f sensor(static_cast<float>(t), 0.f, 0.f);
  for (size_t i = 0; i < scan.size(); ++i) {
    if (!m.moving_points[i]) continue;
    const Eigen::Vector3f world = scan.xyz[i] + sensor + kSensorHeight;
    ++c.flagged;
    c.on_creeping += creepingCar(t, stops_at).contains(world, 0.05f);
    c.on_parked += kParkedCar.contains(world, 0.05f);
  }
  return c;
}

/// Frames 0..last in order; the counts of the last.
Counts runThrough(LidarMotionSegmenter& segmenter, const Sequence& s, size_t last, bool poses) {
  InstanceMasks m;
  for (size_t t = 0; t <= last; ++t) m = segmenter.segment(cv::Mat(), cv::Mat(), s.context(t, poses));
  return count(s.scans[last], last, m, s.stops_at);
}

LidarMotionSegmenterConfig exactPoses() {
  LidarMotionSegmenterConfig c;
  c.refine_poses = LidarMotionSegmenterConfig::Refine::kNever;
  return c;
}

TEST(LidarMotionFarNeighbours, FindACreepingCarThatTwoScansMissAndLeaveAParkedOneAlone) {
  const Sequence s(false);
  LidarMotionSegmenterConfig two_scans = exactPoses();
  two_scans.far_offsets.clear();
  LidarMotionSegmenter near_only(two_scans), with_far(exactPoses());
  const Counts near = runThrough(near_only, s, 12, true);
  const Counts far = runThrough(with_far, s, 12, true);
  EXPECT_EQ(near.flagged, 0u);
  EXPECT_GT(far.on_creeping, 50u);
  EXPECT_EQ(far.on_creeping, far.flagged);  // the parked car and the road stay static
  EXPECT_EQ(far.on_parked, 0u);
}

TEST(LidarMotionFarNeighbours, ChainTheSegmentersOwnPosesWhenTheCallerHasNone) {
  // A street to register against; no poses in the context: ICP for t-1 and t+1 (the first from
  // several starts), world poses chained over consecutive frames, far neighbours refined.
  const Sequence s(true);
  LidarMotionSegmenter segmenter;
  const Counts c = runThrough(segmenter, s, 12, false);
  EXPECT_GT(c.on_creeping, 50u);
  EXPECT_GE(c.on_creeping, c.flagged * 95 / 100);
  EXPECT_EQ(c.on_parked, 0u);
}

TEST(LidarMotionFarNeighbours, FramesThatGoBackStartAfresh) {
  const Sequence s(false);
  LidarMotionSegmenter segmenter(exactPoses());
  EXPECT_GT(runThrough(segmenter, s, 12, true).on_creeping, 50u);
  // Frame 12 again (a new run over the sequence): the kept frames 0-11 are forgotten, so only
  // t-1 and t+1 are neighbours and the creeping car is not found.
  const InstanceMasks again = segmenter.segment(cv::Mat(), cv::Mat(), s.context(12, true));
  EXPECT_EQ(count(s.scans[12], 12, again).flagged, 0u);
  // Without frame indices nothing is kept either.
  SegmentationContext no_index = s.context(12, true);
  no_index.frame.reset();
  EXPECT_EQ(count(s.scans[12], 12, segmenter.segment(cv::Mat(), cv::Mat(), no_index)).flagged, 0u);
}

TEST(LidarMotionFarNeighbours, TrackingCarriesACarOnForAFewFramesButNoChainKeepsAStoppedOne) {
  // The car creeps 0.2 m per frame until frame 8 and stands from then on.
  const Sequence s(false, 8);
  LidarMotionSegmenterConfig no_tracking = exactPoses();
  no_tracking.track_frames = 0;
  LidarMotionSegmenter with(exactPoses()), without(no_tracking);
  for (size_t t = 0; t < kFrames; ++t) {
    const Counts a = count(s.scans[t], t, with.segment(cv::Mat(), cv::Mat(), s.context(t, true)), 8);
    const Counts b = count(s.scans[t], t, without.segment(cv::Mat(), cv::Mat(), s.context(t, true)), 8);
    EXPECT_EQ(a.on_creeping, a.flagged) << t;  // nothing but the car
    if (t >= 2 && t <= 7) {  // creeping, with far neighbours: both find it
      EXPECT_GT(b.on_creeping, 300u) << t;
      EXPECT_EQ(a.flagged, b.flagged) << t;
    } else if (t >= 8 && t <= 10) {  // just stopped: tracking carries it on track_frames (3)
      EXPECT_GT(a.on_creeping, 300u) << t;
      EXPECT_EQ(b.flagged, 0u) << t;
    } else if (t >= 11) {  // then no evidence is left: tracked flags do not carry on themselves
      EXPECT_EQ(a.flagged, 0u) << t;
      EXPECT_EQ(b.flagged, 0u) << t;
    }
  }
}

TEST(LidarMotionFarNeighbours, ParseTheirOptions) {
  EXPECT_EQ(LidarMotionSegmenterConfig{}.far_offsets, (std::vector<int>{3, 6, 10}));
  EXPECT_TRUE(LidarMotionSegmenterConfig{}.motion.shift_test);
  EXPECT_TRUE(lidarMotionConfigFromOptions({{"far_offsets", "none"}}).far_offsets.empty());
  EXPECT_EQ(lidarMotionConfigFromOptions({{"far_offsets", "4,8"}}).far_offsets, (std::vector<int>{4, 8}));
  EXPECT_FALSE(lidarMotionConfigFromOptions({{"shift_test", "false"}}).motion.shift_test);
  EXPECT_EQ(lidarMotionConfigFromOptions({{"far_icp_iterations", "0"}}).far_icp_iterations, 0);
  EXPECT_EQ(LidarMotionSegmenterConfig{}.track_frames, 3);
  const LidarMotionSegmenterConfig people = lidarMotionConfigFromOptions(
      {{"person_min_extent", "0.6"}, {"person_min_height", "1.4"}, {"person_max_height", "2"}, {"person_min_flagged_share", "0.8"}});
  EXPECT_DOUBLE_EQ(people.motion.person_min_extent, 0.6);
  EXPECT_DOUBLE_EQ(people.motion.person_min_height, 1.4);
  EXPECT_DOUBLE_EQ(people.motion.person_max_height, 2.0);
  EXPECT_DOUBLE_EQ(people.motion.person_min_flagged_share, 0.8);
  EXPECT_EQ(lidarMotionConfigFromOptions({{"track_frames", "0"}}).track_frames, 0);
  EXPECT_NE(test::errorOf([] { lidarMotionConfigFromOptions({{"track_frames", "-1"}}); }).find("not a count"),
            std::string::npos);
  EXPECT_EQ(lidarMotionConfigFromOptions({{"icp_iterations", "4"}}).projective.max_iterations, 4);
  EXPECT_NE(test::errorOf([] { lidarMotionConfigFromOptions({{"far_offsets", "1,5"}}); }).find("2..100 frames"),
            std::string::npos);
  EXPECT_NE(test::errorOf([] { lidarMotionConfigFromOptions({{"far_offsets", "3,x"}}); }).find("not a number: 'x'"),
            std::string::npos);
  EXPECT_NE(test::errorOf([] { lidarMotionConfigFromOptions({{"shift_test", "maybe"}}); }).find("true or false"),
            std::string::npos);
  EXPECT_NE(test::errorOf([] { lidarMotionConfigFromOptions({{"icp_iterations", "1000"}}); }).find("at most 100"),
            std::string::npos);
}

}  // namespace
}  // namespace riw::lidar_motion
