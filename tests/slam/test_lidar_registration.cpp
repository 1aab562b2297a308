// Scan-to-map registration and the LiDAR odometry facade on scans with a known answer: a scan
// registered to itself under a known transform (real KITTI and ray-cast), a constant-velocity
// drive down a ray-cast street, and the degenerate inputs (empty scans, skipped frames).
#include <riw/datasets/kitti_io.hpp>
#include <riw/slam/lidar/lidar_odometry.hpp>

#include <gtest/gtest.h>

#include "lidar_scene.hpp"
#include "test_support.hpp"

namespace riw::slam::lidar {
namespace {

SE3 pose(double x, double y, double z, double roll_deg, double pitch_deg, double yaw_deg) {
  const double d = M_PI / 180.0;
  const Eigen::Quaterniond q = Eigen::AngleAxisd(yaw_deg * d, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(pitch_deg * d, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(roll_deg * d, Eigen::Vector3d::UnitX());
  return SE3(q, {x, y, z});
}

double angleDeg(const SE3& a, const SE3& b) { return rotationAngle((a.inverse() * b).rotation()) * 180.0 / M_PI; }

PointCloud transformed(const PointCloud& cloud, const SE3& T) {
  PointCloud out = cloud;
  for (auto& p : out.xyz) p = (T * p.cast<double>()).cast<float>();
  return out;
}

TEST(LidarRegistration, RealScanRegisteredToItselfUnderAKnownTransform) {
  RIW_REQUIRE_DATA("kitti-mini/sequences/07/velodyne");
  const PointCloud scan = kitti::readVelodyne(test::sharedData("kitti-mini/sequences/07/velodyne/000000.bin"));
  // The sensor moved by T: the same world seen from T has points T^-1 p.
  const SE3 T = pose(1.2, -0.3, 0.05, 0.3, -0.4, 4.0);
  LidarOdometry odometry;
  odometry.process(scan);
  const LidarFrameResult r = odometry.process(transformed(scan, T.inverse()));
  EXPECT_TRUE(r.converged) << r.warning;
  EXPECT_LT((r.pose.translation() - T.translation()).norm(), 0.01) << r.pose.translation().transpose();
  EXPECT_LT(angleDeg(r.pose, T), 0.03);
  EXPECT_GT(r.edge_matches, 100);
  EXPECT_GT(r.plane_matches, 300);
}

TEST(LidarRegistration, RayCastStreetScanFromAKnownPose) {
  // Without a motion prior: an urban step and a highway step (2.5 m, 90 km/h at 10 Hz).
  const test_scene::Street street = test_scene::Street::standard();
  const PointCloud first_scan = test_scene::scan(street, SE3());
  for (const SE3& T : {pose(0.9, 0.15, 0.03, 0.2, 0.3, 2.0), pose(2.5, -0.1, 0.0, 0.0, 0.2, -1.0)}) {
    LidarOdometry odometry;
    const LidarFrameResult first = odometry.process(first_scan);
    EXPECT_TRUE(first.keyframe);
    EXPECT_EQ(first.pose.translation().norm(), 0.0);
    const LidarFrameResult r = odometry.process(test_scene::scan(street, T));
    EXPECT_TRUE(r.converged) << r.warning;
    EXPECT_LT((r.pose.translation() - T.translation()).norm(), 0.02) << r.pose.translation().transpose();
    EXPECT_LT(angleDeg(r.pose, T), 0.05);
  }
}

TEST(LidarRegistration, ConstantVelocityDriveDownTheStreet) {
  // 20 frames at 1.0 m/frame with a slow yaw drift and noisy ranges (1 cm).
  const test_scene::Street street = test_scene::Street::standard();
  test_scene::SensorModel model;
  model.noise_sigma = 0.01;
  model.steps = 1200;
  const SE3 step = pose(1.0, 0.02, 0.0, 0.0, 0.0, 0.15);
  SE3 truth = pose(-15, 0, 0, 0, 0, 0);
  const SE3 start = truth;
  LidarOdometry odometry;
  for (int i = 0; i < 20; ++i) {
    const LidarFrameResult r = odometry.process(test_scene::scan(street, truth, model, 100 + i));
    EXPECT_TRUE(r.warning.empty()) << "frame " << i << ": " << r.warning;
    truth = truth * step;
  }
  const SE3 truth_last = start.inverse() * (truth * step.inverse());
  const SE3 est_last = odometry.poses().back();
  // 19 m driven: below 0.5% translation drift and 0.1 deg heading.
  EXPECT_LT((est_last.translation() - truth_last.translation()).norm(), 0.095)
      << est_last.translation().transpose() << " vs " << truth_last.translation().transpose();
  EXPECT_LT(angleDeg(est_last, truth_last), 0.1);
}

TEST(LidarRegistration, EmptyScansAndSkippedFramesUseTheConstantVelocityPrediction) {
  const test_scene::Street street = test_scene::Street::standard();
  const SE3 step = pose(0.8, 0.0, 0.0, 0.0, 0.0, 0.5);
  LidarOdometry odometry;
  // Frame 0 empty: a warning, the identity, and the next scan seeds the map.
  const LidarFrameResult empty = odometry.process(PointCloud());
  EXPECT_FALSE(empty.warning.empty());
  EXPECT_FALSE(empty.converged);
  PointCloud nan_only;
  for (int i = 0; i < 5000; ++i) nan_only.push({std::nanf(""), 0, 0}, 0);
  EXPECT_FALSE(odometry.process(nan_only).warning.empty());
  odometry.process(test_scene::scan(street, SE3()));
  odometry.process(test_scene::scan(street, step));
  const SE3 velocity = odometry.poses()[2].inverse() * odometry.poses()[3];
  EXPECT_LT((velocity.translation() - step.translation()).norm(), 0.02);
  const LidarFrameResult skipped = odometry.skipFrame("bad frame");
  EXPECT_TRUE(skipped.skipped);
  EXPECT_NE(skipped.warning.find("bad frame"), std::string::npos);
  const SE3 expected = odometry.poses()[3] * velocity;
  EXPECT_LT((skipped.pose.translation() - expected.translation()).norm(), 1e-9);
  // Registration goes on after the gap from the predicted pose.
  const LidarFrameResult next = odometry.process(test_scene::scan(street, step * step * step));
  EXPECT_TRUE(next.converged) << next.warning;
  EXPECT_LT((next.pose.translation() - (step * step * step).translation()).norm(), 0.03);
  EXPECT_EQ(odometry.poses().size(), 6u);
}

TEST(LidarRegistration, AnAlternativeInitialGuessWinsWhenItRegistersBetter) {
  // The pipeline passes its LiDAR-only prediction next to a visual guess: whichever start
  // registers with more inliers is kept, so a guess 2.5 m off cannot drag the pose away.
  const test_scene::Street street = test_scene::Street::standard();
  const SE3 step = pose(0.5, 0.0, 0.0, 0.0, 0.0, 0.2);
  const SE3 truth = step * step;
  const SE3 far_off = truth * pose(2.5, 0.3, 0.0, 0.0, 0.0, 2.0), close = truth * pose(0.1, 0.0, 0.0, 0.0, 0.0, 0.1);
  for (const bool visual_is_wrong : {true, false}) {
    LidarOdometry odometry;
    odometry.process(test_scene::scan(street, SE3()));
    odometry.process(test_scene::scan(street, step));
    const SE3 guess = visual_is_wrong ? far_off : close, alternative = visual_is_wrong ? close : far_off;
    const LidarFrameResult r = odometry.process(test_scene::scan(street, truth), guess, step, {alternative});
    EXPECT_EQ(r.used_alternative, visual_is_wrong);
    EXPECT_LT((r.pose.translation() - truth.translation()).norm(), 0.03) << r.pose.translation().transpose();
    EXPECT_LT(angleDeg(r.pose, truth), 0.1);
    EXPECT_LT((r.prediction.translation() - close.translation()).norm(), 1e-12);
  }
}

TEST(LidarRegistration, ConfigFromYamlOverridesDefaultsAndRejectsUnknownKeys) {
  ConfigReader reader = ConfigReader::fromString(
      "deskew: true\nregistration:\n  max_iterations: 7\n  loss: cauchy\nmap:\n  planes: {voxel_size: 0.8}\n");
  const LidarOdometryConfig c = LidarOdometryConfig::fromConfig(reader);
  reader.finish();
  EXPECT_TRUE(c.deskew);
  EXPECT_EQ(c.registration.max_iterations, 7);
  EXPECT_EQ(c.registration.loss, "cauchy");
  EXPECT_DOUBLE_EQ(c.map.planes.voxel_size, 0.8);
  EXPECT_EQ(c.features.neighbours, FeatureConfig{}.neighbours);
  ConfigReader bad = ConfigReader::fromString("registration:\n  max_iteration: 7\n", "bad.yaml");
  LidarOdometryConfig::fromConfig(bad);
  EXPECT_THROW(bad.finish(), Error);
  ConfigReader bad_loss = ConfigReader::fromString("registration: {loss: l2}\n");
  EXPECT_THROW(LidarOdometryConfig::fromConfig(bad_loss), Error);
}

}  // namespace
}  // namespace riw::slam::lidar
