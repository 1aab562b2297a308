// `riwslam run --mode lidar` end to end on the real kitti-mini scans (01 highway, 07 urban):
// frame-to-frame translation RPE against the ground truth (KISS-ICP v1.2.3 on the same frames:
// 6.7 cm on 01, 2.7 cm on 07), the oracle segmenter, the run report, and the bad-frame cases.
#include <riw/datasets/kitti_io.hpp>
#include <riw/slam/trajectory_metrics.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>

#include "test_support.hpp"

namespace riw::slam {
namespace {

namespace fs = std::filesystem;

std::string mini(const std::string& rel) { return test::sharedData("kitti-mini/" + rel); }

RpeResult runAndEvaluate(const std::string& seq, const std::string& extra, nlohmann::json* report = nullptr) {
  test::TempDir tmp;
  const std::string out = tmp.file("poses.txt");
  const auto r = test::runCli("run --sequence " + mini("sequences/" + seq) + " --out " + out +
                              " --mode lidar --no-progress " + extra);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const auto est = kitti::readPoses(out);
  const auto gt = kitti::readPoses(mini("poses/" + seq + ".txt"));
  EXPECT_EQ(est.size(), gt.size());
  if (report) *report = nlohmann::json::parse(test::readFile(tmp.file("poses.report.json")));
  return relativePoseErrorFrames(gt, est, 1);
}

// RPE limits are 1.5x the values measured (printed by each test).
TEST(LidarKitti, HighwaySequence01FrameToFrameRpeBelow4_3cm) {
  RIW_REQUIRE_DATA("kitti-mini/sequences", "kitti-mini/poses");
  nlohmann::json report;
  const RpeResult rpe = runAndEvaluate("01", "", &report);
  std::printf("kitti-mini 01: frame-to-frame RPE %.2f cm, %.3f deg\n", 100 * rpe.trans_rmse_m, rpe.rot_rmse_deg);
  EXPECT_EQ(rpe.num_pairs, 9);
  EXPECT_LT(rpe.trans_rmse_m, 0.043);  // measured 2.88 cm
  EXPECT_LT(rpe.rot_rmse_deg, 0.09);   // measured 0.059 deg
  // The report: every frame, per-stage timings, features, no warnings on good data.
  EXPECT_EQ(report["frames"], 10);
  EXPECT_EQ(report["per_frame"].size(), 10u);
  EXPECT_EQ(report["warnings"].size(), 0u);
  for (const char* stage : {"load", "preprocess", "features", "registration", "map_update", "total"})
    EXPECT_TRUE(report["timing_ms"].contains(stage)) << stage;
  EXPECT_GT(report["edges_per_frame"]["mean"].get<double>(), 100);
  EXPECT_GT(report["planes_per_frame"]["mean"].get<double>(), 500);
  EXPECT_EQ(report["converged_frames"], 10);
}

TEST(LidarKitti, UrbanSequence07FrameToFrameRpeBelow1_05cm) {
  RIW_REQUIRE_DATA("kitti-mini/sequences", "kitti-mini/poses");
  const RpeResult rpe = runAndEvaluate("07", "");
  std::printf("kitti-mini 07: frame-to-frame RPE %.2f cm, %.3f deg\n", 100 * rpe.trans_rmse_m, rpe.rot_rmse_deg);
  EXPECT_LT(rpe.trans_rmse_m, 0.0105);  // measured 0.69 cm
  EXPECT_LT(rpe.rot_rmse_deg, 0.042);   // measured 0.028 deg
}

TEST(LidarKitti, OracleSegmenterDropsMovingPointsAndKeepsAccuracy) {
  RIW_REQUIRE_DATA("kitti-mini/sequences", "kitti-mini/poses");
  nlohmann::json report;
  const RpeResult rpe = runAndEvaluate("07", "--segmenter oracle", &report);
  std::printf("kitti-mini 07 oracle: frame-to-frame RPE %.2f cm\n", 100 * rpe.trans_rmse_m);
  EXPECT_LT(rpe.trans_rmse_m, 0.0105);  // measured 0.69 cm, as without masks
  // Every point labelled moving (classes 252-259) is dropped, and nothing else.
  size_t moving = 0;
  for (const auto& e : std::filesystem::directory_iterator(mini("sequences/07/labels")))
    for (uint32_t l : kitti::readLabels(e.path().string())) moving += isMovingClass(labelClass(l)) ? 1 : 0;
  EXPECT_GT(moving, 0u);
  EXPECT_EQ(report["dynamic_points_dropped"].get<size_t>(), moving);
  EXPECT_EQ(report["segmenter"], "oracle");
}

/// A 4-frame copy of kitti-mini 07 in a temp dir (calib, times, scans), one scan replaced.
struct SmallSequence {
  test::TempDir root;
  std::string dir = root.file("sequences/07");
  SmallSequence() {
    fs::create_directories(dir + "/velodyne");
    fs::copy_file(mini("sequences/07/calib.txt"), dir + "/calib.txt");
    for (int i = 0; i < 4; ++i) {
      const std::string name = kitti::frameName(i) + ".bin";
      fs::copy_file(mini("sequences/07/velodyne/" + name), dir + "/velodyne/" + name);
    }
  }
  std::string scan(int i) const { return dir + "/velodyne/" + kitti::frameName(i) + ".bin"; }
};

TEST(LidarKitti, TruncatedScanStopsTheRunAndKeepsThePartialPoses) {
  RIW_REQUIRE_DATA("kitti-mini/sequences", "kitti-mini/poses");
  SmallSequence seq;
  fs::resize_file(seq.scan(2), 16 * 1000 + 7);  // not a multiple of 16 bytes
  const std::string out = seq.root.file("out/poses.txt");
  const auto r = test::runCli("run --sequence " + seq.dir + " --out " + out + " --mode lidar --no-progress");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("000002.bin"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  ASSERT_TRUE(fs::exists(out + ".partial"));
  EXPECT_EQ(kitti::readPoses(out + ".partial").size(), 2u);
}

TEST(LidarKitti, SkipBadFramesPredictsThemAndGoesOn) {
  RIW_REQUIRE_DATA("kitti-mini/sequences", "kitti-mini/poses");
  SmallSequence seq;
  fs::resize_file(seq.scan(2), 16 * 1000 + 7);
  test::writeFile(seq.scan(1), "");  // an empty scan: a warning, not an error
  const std::string out = seq.root.file("poses.txt");
  const auto r =
      test::runCli("run --sequence " + seq.dir + " --out " + out + " --mode lidar --no-progress --skip-bad-frames");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(kitti::readPoses(out).size(), 4u);
  EXPECT_FALSE(fs::exists(out + ".partial"));
  const auto report = nlohmann::json::parse(test::readFile(seq.root.file("poses.report.json")));
  ASSERT_EQ(report["warnings"].size(), 2u);
  EXPECT_EQ(report["warnings"][0]["frame"], 1);
  EXPECT_NE(report["warnings"][0]["message"].get<std::string>().find("near-empty"), std::string::npos);
  EXPECT_EQ(report["warnings"][1]["frame"], 2);
  EXPECT_NE(report["warnings"][1]["message"].get<std::string>().find("000002.bin"), std::string::npos);
  EXPECT_EQ(report["skipped_frames"], 1);
}

TEST(LidarKitti, RunRejectsBadOptions) {
  RIW_REQUIRE_DATA("kitti-mini/sequences", "kitti-mini/poses");
  test::TempDir tmp;
  const std::string base = "run --sequence " + mini("sequences/07") + " --out " + tmp.file("p.txt") + " --no-progress";
  auto r = test::runCli(base + " --mode lidar --frames 5:3");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("empty range"), std::string::npos) << r.err;
  EXPECT_NE(test::runCli(base + " --mode lidar --segmenter nope").exit_code, 0);
  test::writeFile(tmp.file("c.yaml"), "lidar:\n  registration:\n    max_iteratons: 3\n");
  r = test::runCli(base + " --mode lidar --config " + tmp.file("c.yaml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("max_iteratons"), std::string::npos) << r.err;
  // A frame range: 3 frames, poses relative to frame 4.
  r = test::runCli(base + " --mode lidar --frames 4:7");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const auto poses = kitti::readPoses(tmp.file("p.txt"));
  ASSERT_EQ(poses.size(), 3u);
  EXPECT_LT(poses[0].translation().norm(), 1e-9);
}

}  // namespace
}  // namespace riw::slam
