// The visual-lidar pipeline's first motion estimate on real KITTI frames (kitti-mini 01, highway,
// frames 0 and 1): the LiDAR candidates, the camera's score of the true motion against a wrong
// one, and the choice between candidates.
#include <riw/datasets/kitti_io.hpp>
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/slam/pipeline/motion_bootstrap.hpp>

#include <gtest/gtest.h>

#include "test_support.hpp"

namespace riw::slam {
namespace {

struct TwoFrames {
  KittiCalibration calib;
  Frame f0, f1;
  SE3 T_velo0_velo1;  // ground truth
};

TwoFrames load() {
  const KittiSequence seq = KittiSequence::open(test::sharedData("kitti-mini/sequences/01"));
  FrameContent content;
  content.image = true;
  content.labels = false;
  TwoFrames t{seq.calibration(), seq.load(0, content), seq.load(1, content), SE3()};
  const std::vector<SE3> gt = kitti::readPoses(test::sharedData("kitti-mini/poses/01.txt"));
  const SE3 Tr = t.calib.T_cam0_velo;
  t.T_velo0_velo1 = Tr.inverse() * gt[0].inverse() * gt[1] * Tr;
  return t;
}

TEST(MotionBootstrap, LidarCandidatesContainTheTrueMotion) {
  RIW_REQUIRE_DATA("kitti-mini/sequences/01", "kitti-mini/poses/01.txt");
  const TwoFrames t = load();
  const std::vector<BootstrapCandidate> c = lidarBootstrapCandidates(lidar::LidarOdometryConfig{}, t.f0.scan, t.f1.scan);
  ASSERT_FALSE(c.empty());
  double best = 1e9;
  for (const BootstrapCandidate& k : c) {
    best = std::min(best, (k.T_velo0_velo1.translation() - t.T_velo0_velo1.translation()).norm());
    EXPECT_GT(k.lidar_inliers, 0u);
  }
  EXPECT_LT(best, 0.05);  // ~1 m of motion, found within 5 cm
  for (size_t i = 0; i < c.size(); ++i)  // distinct candidates only
    for (size_t j = i + 1; j < c.size(); ++j)
      EXPECT_GE((c[i].T_velo0_velo1.translation() - c[j].T_velo0_velo1.translation()).norm(), 0.1);
}

TEST(MotionBootstrap, TheCameraPrefersTheTrueMotionToAWrongOne) {
  RIW_REQUIRE_DATA("kitti-mini/sequences/01", "kitti-mini/poses/01.txt");
  const TwoFrames t = load();
  visual::DirectTracker tracker = visual::DirectTracker::forKitti(t.calib, t.f0.image.size());
  const SE3 T_velo_cam = t.calib.T_cam_velo(2).inverse();
  tracker.setKeyframe(t.f0.image, t.f0.scan, {}, T_velo_cam);
  const double truth = scorePhotometrically(tracker, t.f1.image, T_velo_cam, t.T_velo0_velo1);
  // The motion a periodic scene could alias to: standstill, and 1.5 m too far.
  const double standstill = scorePhotometrically(tracker, t.f1.image, T_velo_cam, SE3());
  const SE3 too_far = t.T_velo0_velo1 * SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1.5, 0, 0));
  const double far = scorePhotometrically(tracker, t.f1.image, T_velo_cam, too_far);
  EXPECT_GT(truth, 0.7);
  EXPECT_GT(truth, standstill + 0.1);
  EXPECT_GT(truth, far + 0.1);
}

TEST(MotionBootstrap, PicksTheBestPhotometricRatioThenTheMostLidarInliers) {
  EXPECT_FALSE(pickBootstrapCandidate({}).has_value());
  const SE3 a(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.2, 0, 0));
  const SE3 b(Eigen::Quaterniond::Identity(), Eigen::Vector3d(2.2, 0, 0));
  // The LiDAR's favourite (more inliers) loses to the camera's.
  auto pick = pickBootstrapCandidate({{a, 2076, 0.76}, {b, 2061, 0.90}});
  ASSERT_TRUE(pick);
  EXPECT_DOUBLE_EQ(pick->T_velo0_velo1.translation().x(), 2.2);
  // Equal photometric support: the LiDAR decides.
  pick = pickBootstrapCandidate({{a, 2076, 0.5}, {b, 2061, 0.5}});
  EXPECT_DOUBLE_EQ(pick->T_velo0_velo1.translation().x(), 0.2);
}

}  // namespace
}  // namespace riw::slam
