// `riwslam run --mode visual-lidar` end to end on a synthetic sequence generated at test time.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

#include "test_support.hpp"

namespace fs = std::filesystem;

namespace riw {
namespace {

using test::runCli;

/// One short synthetic jam sequence (moving cars, labels, masks) shared by the tests here.
class CliRunPipeline : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    const auto r = runCli("synth --out " + dir_->path() + " --frames 30 --seed 11 --scenario jam --quiet");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string seq() { return dir_->path() + "/sequences/00"; }
  static std::string gt() { return dir_->path() + "/poses/00.txt"; }
  static std::string out(const std::string& name) { return dir_->path() + "/" + name; }
  static nlohmann::json evalJson(const std::string& est) {
    const auto r = runCli("eval --gt " + gt() + " --est " + est + " --lengths 1,2 --json");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(r.out)["estimates"].begin().value();
  }
  static test::TempDir* dir_;
};
test::TempDir* CliRunPipeline::dir_ = nullptr;

size_t lineCount(const std::string& path) {
  std::ifstream in(path);
  size_t n = 0;
  std::string line;
  while (std::getline(in, line)) n += !line.empty();
  return n;
}

TEST_F(CliRunPipeline, VisualLidarIsTheDefaultModeAndTracksTheGroundTruth) {
  const auto r = runCli("run --no-progress --sequence " + seq() + " --out " + out("vl.txt"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(lineCount(out("vl.txt")), 30u);
  const auto report = nlohmann::json::parse(test::readFile(out("vl.report.json")));
  EXPECT_EQ(report["mode"], "visual-lidar");
  EXPECT_GE(report["keyframes"].get<int>(), 3);
  for (const char* stage : {"tracking", "lidar_mapping", "dynamic_filter", "frame_total"})
    EXPECT_TRUE(report["timing_ms"].contains(stage)) << stage;
  // In a jam the cars around the ego move with it and bias direct tracking; oracle masks must
  // remove most of that bias (issue goal: t_err with masks <= 0.7x without). Measured on this
  // sequence: RPE 11.7 cm -> 3.6 cm per frame, t_err 7.1% -> 1.4% (2 m segments).
  const auto o = runCli("run --no-progress --sequence " + seq() + " --out " + out("vl_oracle.txt") + " --segmenter oracle");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const auto none = evalJson(out("vl.txt")), oracle = evalJson(out("vl_oracle.txt"));
  EXPECT_LT(oracle["rpe_frame_trans_rmse_m"].get<double>(), 0.06);
  EXPECT_LT(oracle["t_err_percent"].get<double>(), 0.7 * none["t_err_percent"].get<double>());
  EXPECT_LT(oracle["rpe_frame_trans_rmse_m"].get<double>(), 0.7 * none["rpe_frame_trans_rmse_m"].get<double>());
}

TEST_F(CliRunPipeline, OracleMasksRemovePointsAndMapsAreWritten) {
  const std::string maps = out("maps_oracle");
  const auto r = runCli("run --no-progress --sequence " + seq() + " --out " + out("oracle.txt") +
                        " --segmenter oracle --map-out " + maps);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto report = nlohmann::json::parse(test::readFile(out("oracle.report.json")));
  EXPECT_GT(report["dynamic_points"]["mask_removed"].get<int>(), 100);
  for (const char* f : {"map_cleaned.pcd", "map_cleaned.ply", "map_cleaned_full.pcd", "map_accumulated.pcd", "octomap.bt",
                        "removed_points.pcd", "map_topview.png", "pcd/000000.pcd"})
    EXPECT_GT(fs::exists(maps + "/" + f) ? fs::file_size(maps + "/" + f) : 0u, 100u) << f;
  // The cleaned map scores against the labels with the poses it was built with.
  const auto e = runCli("map-eval --map " + maps + "/map_cleaned.pcd --sequence " + seq() + " --poses " +
                        out("oracle.txt") + " --keyframes " + maps + "/pcd --json");
  ASSERT_EQ(e.exit_code, 0) << e.err;
  // Against the scans the map was built from, at the run's poses (camera 0 -> velodyne world).
  const auto scores = nlohmann::json::parse(e.out);
  EXPECT_EQ(scores["frames_used"].get<size_t>(), static_cast<size_t>(std::distance(fs::directory_iterator(maps + "/pcd"),
                                                                                    fs::directory_iterator())));
  // Measured on these 30 frames (4 fused scans): SA 98.6 %, DA 79.7 %; before OctoMap and the
  // visibility check (map_accumulated, masked points already out) DA is 63.5 %.
  EXPECT_GT(scores["SA"].get<double>(), 97.0);
  EXPECT_GT(scores["DA"].get<double>(), 70.0);
  const auto raw = runCli("map-eval --map " + maps + "/map_accumulated.pcd --sequence " + seq() + " --poses " +
                          out("oracle.txt") + " --keyframes " + maps + "/pcd --json");
  ASSERT_EQ(raw.exit_code, 0) << raw.err;
  EXPECT_GT(scores["DA"].get<double>(), nlohmann::json::parse(raw.out)["DA"].get<double>() + 10.0);
  // DynamicMap_Benchmark's own rule (raw ground-truth points, a map point within 0.05 m) scores
  // the 0.1 m voxel map low for storage alone; the full-resolution map (every kept fused point)
  // scores the cleaning: about the voxel map's SA on its own grid, with the same cleaning.
  auto mapEval = [&](const std::string& map, const std::string& extra) {
    const auto r = runCli("map-eval --map " + maps + "/" + map + " --sequence " + seq() + " --poses " + out("oracle.txt") +
                          " --keyframes " + maps + "/pcd --json" + extra);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(r.out);
  };
  const auto full = mapEval("map_cleaned_full.pcd", "");
  const auto voxel_raw_rule = mapEval("map_cleaned.pcd", " --voxel 0");
  EXPECT_GT(full["SA"].get<double>(), voxel_raw_rule["SA"].get<double>() + 3.0);
  EXPECT_NEAR(full["SA"].get<double>(), scores["SA"].get<double>(), 1.5);
  EXPECT_GT(full["DA"].get<double>(), 70.0);
}

TEST_F(CliRunPipeline, TruncatedScanStopsWithPartialPosesOrIsSkipped) {
  // A copy of the sequence whose frame 12 scan is cut mid-point.
  const std::string bad = out("bad/sequences/00");
  fs::create_directories(bad);
  fs::copy(seq(), bad, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  fs::resize_file(bad + "/velodyne/000012.bin", 16 * 1000 + 7);
  const auto r = runCli("run --no-progress --sequence " + bad + " --out " + out("bad.txt"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("000012.bin"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out("bad.txt")));
  ASSERT_TRUE(fs::exists(out("bad.txt.partial")));
  EXPECT_EQ(lineCount(out("bad.txt.partial")), 12u);
  const auto s = runCli("run --no-progress --sequence " + bad + " --out " + out("skip.txt") + " --skip-bad-frames");
  ASSERT_EQ(s.exit_code, 0) << s.err;
  EXPECT_EQ(lineCount(out("skip.txt")), 30u);
  EXPECT_NE(s.err.find("000012.bin"), std::string::npos);
  // A later run that ends writes bad.txt and takes the out-of-date bad.txt.partial away.
  const auto again = runCli("run --no-progress --sequence " + seq() + " --frames 0:4 --out " + out("bad.txt"));
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(lineCount(out("bad.txt")), 4u);
  EXPECT_FALSE(fs::exists(out("bad.txt.partial")));
}

TEST_F(CliRunPipeline, BadSegmenterAndModeOptions) {
  auto r = runCli("run --no-progress --sequence " + seq() + " --out " + out("x.txt") + " --segmenter maskrcnn");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("unknown segmenter 'maskrcnn'"), std::string::npos) << r.err;
  r = runCli("run --no-progress --sequence " + seq() + " --out " + out("x.txt") + " --mode stereo");
  EXPECT_EQ(r.exit_code, 2);
  r = runCli("run --no-progress --sequence " + out("nowhere") + " --out " + out("x.txt"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("nowhere"), std::string::npos);
  EXPECT_FALSE(fs::exists(out("x.txt")));
}

}  // namespace
}  // namespace riw
