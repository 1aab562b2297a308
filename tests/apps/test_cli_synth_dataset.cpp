// `riwslam synth-dataset` end to end on a tiny dataset (3 scenes x 2 frames, all scenarios):
// every listed file exists, splits are disjoint and cover every frame, subsets hold the right
// variants, the same seed gives the same bytes, bad options fail cleanly.
#include <riw/datasets/kitti_io.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "test_support.hpp"

namespace riw {
namespace {

namespace fs = std::filesystem;
using test::readFile;
using test::runCli;
using test::TempDir;

const std::vector<std::string> kVariants = {"clear", "fog", "rain", "sunset", "morning", "overcast"};

std::vector<std::vector<std::string>> readTable(const std::string& path) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::vector<std::string> row;
    std::string tok;
    while (ss >> tok) row.push_back(tok);
    rows.push_back(row);
  }
  return rows;
}

class SynthDatasetCli : public ::testing::Test {
 protected:
  // Default settings (variants re-rendered with their light); the relighting fast path is
  // tested in tests/datasets/test_weather_synth.cpp.
  static void SetUpTestSuite() {
    dir_ = std::make_unique<TempDir>();
    result_ = runCli(args(dir_->path() + "/data", 3, 5));
  }
  static std::string args(const std::string& out, int scenes, int seed) {
    return "synth-dataset --out " + out + " --scenes " + std::to_string(scenes) + " --frames 2 --seed " +
           std::to_string(seed) + " --quiet";
  }
  static void TearDownTestSuite() { dir_.reset(); }
  static std::string root() { return dir_->path() + "/data"; }

  static std::unique_ptr<TempDir> dir_;
  static test::CommandResult result_;
};
std::unique_ptr<TempDir> SynthDatasetCli::dir_;
test::CommandResult SynthDatasetCli::result_;

TEST_F(SynthDatasetCli, WritesEveryListedFile) {
  ASSERT_EQ(result_.exit_code, 0) << result_.err;
  EXPECT_NE(result_.out.find("3 scenes, 6 frames per variant (3 train, 3 test)"), std::string::npos) << result_.out;
  EXPECT_FALSE(fs::exists(root() + "/dataset.json.partial"));
  const nlohmann::json j = nlohmann::json::parse(readFile(root() + "/dataset.json"));
  ASSERT_EQ(j["scenes"].size(), 3u);
  std::set<std::string> scenarios;
  for (const auto& s : j["scenes"]) {
    scenarios.insert(s["scenario"].get<std::string>());
    const std::string seq = root() + "/sequences/" + s["sequence"].get<std::string>();
    for (const char* f : {"/calib.txt", "/times.txt", "/scene.json"}) EXPECT_TRUE(fs::exists(seq + f)) << seq << f;
    EXPECT_TRUE(fs::exists(root() + "/poses/" + s["sequence"].get<std::string>() + ".txt"));
    EXPECT_FALSE(fs::exists(seq + "/velodyne"));  // LiDAR only with --with-lidar
    for (const char* frame : {"000000", "000001"}) {
      for (const std::string& v : kVariants) {
        const std::string path = seq + (v == "clear" ? "/image_2/" : "/image_2_" + v + "/") + frame + ".png";
        const cv::Mat img = cv::imread(path, cv::IMREAD_UNCHANGED);
        ASSERT_FALSE(img.empty()) << path;
        EXPECT_EQ(img.type(), CV_8UC3);
        EXPECT_EQ(img.cols, 1241);
        EXPECT_EQ(img.rows, 376);
      }
      const cv::Mat mask = cv::imread(seq + "/moving_masks_2/" + frame + ".png", cv::IMREAD_UNCHANGED);
      ASSERT_FALSE(mask.empty());
      EXPECT_EQ(mask.type(), CV_16UC1);
    }
  }
  EXPECT_EQ(scenarios, (std::set<std::string>{"urban", "highway", "jam"}));
  // Variants differ in appearance only: same size, different pixels.
  const cv::Mat clear = cv::imread(root() + "/sequences/00/image_2/000001.png");
  for (const std::string& v : kVariants) {
    if (v == "clear") continue;
    const cv::Mat other = cv::imread(root() + "/sequences/00/image_2_" + v + "/000001.png");
    EXPECT_GT(cv::norm(clear, other, cv::NORM_L1) / clear.total(), 5.0) << v;
  }
}

TEST_F(SynthDatasetCli, SplitsAreDisjointAndCoverAllFrames) {
  ASSERT_EQ(result_.exit_code, 0) << result_.err;
  std::set<std::string> train, test;
  for (const auto& r : readTable(root() + "/splits/train.txt")) {
    ASSERT_EQ(r.size(), 2u);
    train.insert(r[0] + " " + r[1]);
  }
  for (const auto& r : readTable(root() + "/splits/test.txt")) {
    ASSERT_EQ(r.size(), 2u);
    test.insert(r[0] + " " + r[1]);
  }
  std::set<std::string> all;
  for (const char* s : {"00", "01", "02"})
    for (const char* f : {"000000", "000001"}) all.insert(std::string(s) + " " + f);
  std::set<std::string> both;
  for (const auto& f : train) EXPECT_EQ(test.count(f), 0u) << f;
  both.insert(train.begin(), train.end());
  both.insert(test.begin(), test.end());
  EXPECT_EQ(both, all);
  // Each scene: first frame train, last frame test (contiguous blocks).
  EXPECT_TRUE(train.count("01 000000"));
  EXPECT_TRUE(test.count("01 000001"));
}

TEST_F(SynthDatasetCli, SubsetsHoldTheirVariants) {
  ASSERT_EQ(result_.exit_code, 0) << result_.err;
  const std::map<std::string, std::set<std::string>> expected = {
      {"clear", {"clear"}},
      {"fog", {"fog"}},
      {"rain", {"rain"}},
      {"illumination", {"sunset", "morning", "overcast"}},
      {"all", {kVariants.begin(), kVariants.end()}}};
  for (const char* split : {"train", "test"}) {
    std::set<std::string> frames;
    for (const auto& r : readTable(root() + "/splits/" + split + ".txt")) frames.insert(r[0] + " " + r[1]);
    for (const auto& [name, variants] : expected) {
      std::set<std::string> seen_variants, seen_frames;
      const auto rows = readTable(root() + "/subsets/" + name + "_" + split + ".txt");
      EXPECT_EQ(rows.size(), frames.size() * variants.size()) << name << " " << split;
      for (const auto& r : rows) {
        ASSERT_EQ(r.size(), 3u);
        seen_variants.insert(r[2]);
        seen_frames.insert(r[0] + " " + r[1]);
      }
      EXPECT_EQ(seen_variants, variants) << name;
      EXPECT_EQ(seen_frames, frames) << name << " " << split;
    }
  }
}

TEST_F(SynthDatasetCli, SameSeedSameBytes) {
  ASSERT_EQ(result_.exit_code, 0) << result_.err;
  // Scene 00 depends only on the dataset seed and its own index, so a one-scene run with the
  // same seed must reproduce it byte for byte.
  TempDir again;
  const auto r = runCli(args(again.path(), 1, 5));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  size_t compared = 0;
  for (const auto& entry : fs::recursive_directory_iterator(root() + "/sequences/00")) {
    if (!entry.is_regular_file()) continue;
    const std::string rel = fs::relative(entry.path(), root()).string();
    ASSERT_TRUE(fs::exists(again.file(rel))) << rel;
    EXPECT_EQ(readFile(entry.path().string()), readFile(again.file(rel))) << rel;
    ++compared;
  }
  EXPECT_EQ(compared, 2u * 7u + 3u);  // 2 frames x (6 variants + masks) + calib, times, scene.json
  EXPECT_EQ(readFile(root() + "/poses/00.txt"), readFile(again.file("poses/00.txt")));
  // Another seed gives another world.
  TempDir other;
  ASSERT_EQ(runCli(args(other.path(), 1, 6)).exit_code, 0);
  EXPECT_NE(readFile(root() + "/sequences/00/image_2/000000.png"), readFile(other.file("sequences/00/image_2/000000.png")));
}

TEST(SynthDatasetCliLidar, WithLidarWritesScansAndLabels) {
  TempDir dir;
  test::writeFile(dir.file("fast.yaml"), "weather:\n  rerender: false\n");
  const auto r = runCli("synth-dataset --out " + dir.file("d") + " --scenes 1 --frames 2 --with-lidar --quiet --config " +
                        dir.file("fast.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"000000", "000001"}) {
    const PointCloud scan = kitti::readVelodyne(dir.file("d/sequences/00/velodyne/") + f + ".bin");
    EXPECT_GT(scan.size(), 50000u);
    EXPECT_EQ(kitti::readLabels(dir.file("d/sequences/00/labels/") + f + ".label", scan.size()).size(), scan.size());
  }
  EXPECT_TRUE(nlohmann::json::parse(readFile(dir.file("d/dataset.json")))["with_lidar"].get<bool>());
}

TEST(SynthDatasetCliErrors, BadOptionsFailCleanly) {
  TempDir dir;
  EXPECT_EQ(runCli("synth-dataset --out " + dir.path() + " --frames 0").exit_code, 2);
  EXPECT_EQ(runCli("synth-dataset --out " + dir.path() + " --frames -3").exit_code, 2);
  EXPECT_EQ(runCli("synth-dataset --out " + dir.path() + " --scenes 0").exit_code, 2);
  EXPECT_EQ(runCli("synth-dataset --frames 3").exit_code, 2);  // --out is required
  const auto unwritable = runCli("synth-dataset --out /proc/riw_no_such_dir --scenes 1 --frames 2 --quiet");
  EXPECT_EQ(unwritable.exit_code, 1);
  EXPECT_EQ(unwritable.err.rfind("error: ", 0), 0u) << unwritable.err;
  test::writeFile(dir.file("bad.yaml"), "weather:\n  fog:\n    betta: 0.1\n");
  const auto bad = runCli("synth-dataset --out " + dir.file("out") + " --frames 2 --config " + dir.file("bad.yaml"));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("bad.yaml:3"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("weather.fog.betta"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir.file("out")));  // config errors are found before anything is written
}

}  // namespace
}  // namespace riw
