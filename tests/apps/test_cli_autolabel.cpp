// `riwslam autolabel` end to end on a short synthetic jam generated at test time, scored against
// the generator's labels with `segment-eval --labels`, its output read back as a training set,
// and its input errors; `segment-eval --segmenter lidar-motion` on the same sequence.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include "test_support.hpp"

namespace riw {
namespace {

namespace fs = std::filesystem;
using test::runCli;
using test::TempDir;

class CliAutolabel : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = std::make_unique<TempDir>();
    synth_ = runCli("synth --out " + tmp_->path() + "/data --frames 30 --seed 5 --scenario jam --quiet");
    if (synth_.exit_code != 0) return;
    label_ = runCli("autolabel --sequence " + sequence() + " --poses " + tmp_->path() + "/data/poses/00.txt --out " +
                    out() + " --no-progress");
  }
  static void TearDownTestSuite() { tmp_.reset(); }
  void SetUp() override {
    ASSERT_EQ(synth_.exit_code, 0) << synth_.err;
    ASSERT_EQ(label_.exit_code, 0) << label_.err;
  }
  static std::string sequence() { return tmp_->path() + "/data/sequences/00"; }
  static std::string out() { return tmp_->path() + "/labels_out"; }
  static std::unique_ptr<TempDir> tmp_;
  static test::CommandResult synth_, label_;
};

std::unique_ptr<TempDir> CliAutolabel::tmp_;
test::CommandResult CliAutolabel::synth_, CliAutolabel::label_;

size_t filesIn(const std::string& dir, const std::string& ext) {
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.path().extension() == ext;
  return n;
}

TEST_F(CliAutolabel, LabelsTheJamsMovingCarsAsTheGeneratorDoes) {
  EXPECT_EQ(filesIn(out() + "/labels", ".label"), 30u);
  EXPECT_EQ(filesIn(out() + "/moving_masks_2", ".png"), 30u);
  EXPECT_EQ(filesIn(out() + "/overlay", ".png"), 3u);  // frames 0, 10, 20
  const nlohmann::json summary = nlohmann::json::parse(std::ifstream(out() + "/autolabel.json"));
  EXPECT_EQ(summary["frames"].get<size_t>(), 30u);
  EXPECT_GT(summary["moving_points"].get<size_t>(), 1000u);
  const auto r = runCli("segment-eval --labels " + out() + " --kitti " + sequence() + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json k = nlohmann::json::parse(r.out)["subsets"]["kitti"];
  EXPECT_GE(k["moving_iou"].get<double>(), 80.0) << r.out;  // issue 13's goal on a synthetic jam
}

TEST_F(CliAutolabel, ItsOutputIsATrainingSetOfRealImagesWithPseudoMasks) {
  // The layout `train --data` reads (KITTI layout with moving_masks_2): scored here by the
  // `none` segmenter, which finds nothing, so recall is 0 over the autolabelled instances.
  const auto r = runCli("segment-eval --segmenter none --data " + out() + " --subset all --split all --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json all = nlohmann::json::parse(r.out)["subsets"]["all"];
  EXPECT_EQ(all["frames"].get<size_t>(), 30u);
  EXPECT_GT(all["instances"].get<size_t>(), 10u);
  EXPECT_DOUBLE_EQ(all["recall"].get<double>(), 0.0);
}

TEST_F(CliAutolabel, TheOnlineSegmenterIsScoredOnTheSameSequence) {
  const auto r = runCli("segment-eval --segmenter lidar-motion --kitti " + sequence() + " --poses " + tmp_->path() +
                        "/data/poses/00.txt --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json k = nlohmann::json::parse(r.out)["subsets"]["kitti"];
  EXPECT_GT(k["moving_iou"].get<double>(), 40.0) << r.out;
  EXPECT_GT(k["moving_true_positives"].get<size_t>(), 0u);
}

TEST(CliAutolabelKitti, CreepingCarsOfKittiMini08AreFoundByTheirShift) {
  // kitti-mini 08 at poses from the LiDAR odometry: its cars creep (0.6 m/s) or stand (the
  // largest "moving" car, 43 % of the moving points, stays within 3 cm over the 10 frames), and
  // scans a frame apart hardly see through them. The cluster-shift test took the labels' IoU
  // from 7.4 to 23.6 % (01 72.0, 05 62.9, 07 16.0 unchanged), tracking in both time directions
  // to 45.1 % (a car found in frames 0-2 and 8 by the tests is labelled in all ten; 01 79.8 ->
  // 82.0, 05 and 07 unchanged); the limit is about 1/1.5 of it.
  RIW_REQUIRE_DATA("kitti-mini/sequences/08");
  TempDir tmp;
  const std::string seq = test::sharedData("kitti-mini/sequences/08");
  auto r = runCli("autolabel --sequence " + seq + " --out " + tmp.path() + "/al --no-progress");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = runCli("segment-eval --labels " + tmp.path() + "/al --kitti " + seq + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json k = nlohmann::json::parse(r.out)["subsets"]["kitti"];
  std::printf("kitti-mini 08 autolabel: moving-point IoU %.1f %%\n", k["moving_iou"].get<double>());
  EXPECT_GE(k["moving_iou"].get<double>(), 30.0) << r.out;
}

TEST_F(CliAutolabel, BadInputIsOneLineNamingTheFile) {
  TempDir dir;
  // Poses of the wrong length.
  fs::create_directories(dir.file("short"));
  {
    std::ifstream in(tmp_->path() + "/data/poses/00.txt");
    std::ofstream o(dir.file("short/00.txt"));
    std::string line;
    for (int i = 0; i < 5 && std::getline(in, line); ++i) o << line << '\n';
  }
  auto r = runCli("autolabel --sequence " + sequence() + " --poses " + dir.file("short/00.txt") + " --out " +
                  dir.file("o1") + " --no-progress");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, "error: " + dir.file("short/00.txt") + ": 5 poses for the 30 frames of " + sequence() + "\n");
  // A sequence without scans.
  fs::create_directories(dir.file("noscans"));
  fs::copy_file(sequence() + "/calib.txt", dir.file("noscans/calib.txt"));
  fs::create_directories(dir.file("noscans/image_2"));
  fs::copy_file(sequence() + "/image_2/000000.png", dir.file("noscans/image_2/000000.png"));
  r = runCli("autolabel --sequence " + dir.file("noscans") + " --out " + dir.file("o2") + " --no-progress");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, "error: " + dir.file("noscans") + "/velodyne: no scans (autolabel needs velodyne/NNNNNN.bin)\n");
  EXPECT_EQ(runCli("autolabel --out x").exit_code, 2);  // --sequence is required
}

}  // namespace
}  // namespace riw
