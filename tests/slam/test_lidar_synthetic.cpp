// `riwslam synth` + `riwslam run --mode lidar` end to end: a short generated urban sequence
// (static scene, ray-cast HDL-64-like scans with ground truth) and its drift, with the KITTI
// devkit metric on short segments (the sequence is too short for the 100..800 m ones).
#include <riw/datasets/kitti_io.hpp>
#include <riw/slam/trajectory_metrics.hpp>

#include <gtest/gtest.h>

#include "test_support.hpp"

namespace riw::slam {
namespace {

TEST(LidarSynthetic, GeneratedStaticUrbanSequenceHasLowDrift) {
  test::TempDir tmp;
  const auto synth = test::runCli("synth --out " + tmp.path() + " --sequence 00 --frames 30 --scenario urban --moving 0 --quiet");
  ASSERT_EQ(synth.exit_code, 0) << synth.err;
  const std::string out = tmp.file("est.txt");
  const auto run = test::runCli("run --sequence " + tmp.file("sequences/00") + " --out " + out + " --mode lidar --no-progress");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto gt = kitti::readPoses(tmp.file("poses/00.txt"));
  const auto est = kitti::readPoses(out);
  ASSERT_EQ(est.size(), gt.size());
  KittiMetricConfig metric;
  metric.lengths_m = {10, 20};
  metric.step_frames = 1;
  const KittiMetricResult m = kittiOdometryMetric(gt, est, metric);
  ASSERT_GT(m.num_segments, 0);
  const RpeResult rpe = relativePoseErrorFrames(gt, est, 1);
  std::printf("synthetic urban, 30 frames: t_err %.2f %%, r_err %.3f deg/100m (10/20 m segments), RPE %.2f cm\n",
              m.t_err_percent, m.r_err_deg_per_100m, 100 * rpe.trans_rmse_m);
  EXPECT_LT(m.t_err_percent, 0.8);  // the static-scene goal (on 100..800 m) of issue 4
  EXPECT_LT(rpe.trans_rmse_m, 0.02);
}

}  // namespace
}  // namespace riw::slam
