// `riwslam eval` end to end: table, JSON, plots and every bad-input case.
#include <riw/datasets/kitti_io.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "test_support.hpp"

namespace riw {
namespace {

namespace fs = std::filesystem;
using test::runCli;
using test::TempDir;

/// Straight ahead along z, 1 m per frame, translations scaled by `scale`.
std::vector<SE3> line(int frames, double scale = 1.0) {
  std::vector<SE3> t;
  for (int i = 0; i < frames; ++i) t.emplace_back(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, scale * i));
  return t;
}

// For line(N) against line(N, 1.01) a segment of length L spans L + 1 frames of 1 m, so its
// t_err is 0.01 (L + 1) / L; a segment starting at f (every 10th frame) exists iff
// f + L + 1 <= N - 1. The devkit's figure is the mean over all segments.
double expectedScaledTErrPercent(int frames, int* segments) {
  double sum = 0;
  int count = 0;
  for (int L = 100; L <= 800; L += 100) {
    const int max_first = frames - 1 - (L + 1);
    const int c = max_first < 0 ? 0 : max_first / 10 + 1;
    sum += c * 1.0 * (L + 1) / L;
    count += c;
  }
  *segments = count;
  return sum / count;
}

std::string fixed(double v, int decimals) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

/// The table row that starts with `name`.
std::string rowOf(const std::string& table, const std::string& name) {
  size_t pos = 0;
  while (pos < table.size()) {
    const size_t end = table.find('\n', pos);
    const std::string row = table.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
    if (row.rfind(name + " ", 0) == 0) return row;
    if (end == std::string::npos) break;
    pos = end + 1;
  }
  return "";
}

class CliEval : public ::testing::Test {
 protected:
  void SetUp() override {
    gt = dir.file("gt.txt");
    est = dir.file("run_masks.txt");
    kitti::writePoses(gt, line(kFrames));
    kitti::writePoses(est, line(kFrames, 1.01));
  }
  static constexpr int kFrames = 1001;
  TempDir dir;
  std::string gt, est;
};

TEST_F(CliEval, TableListsEveryEstimateWithItsMetrics) {
  const auto r = runCli("eval --gt " + gt + " --est " + gt + " --est scaled=" + est);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  int segments = 0;
  const double t_err = expectedScaledTErrPercent(kFrames, &segments);
  const std::string scaled = rowOf(r.out, "scaled"), perfect = rowOf(r.out, "gt");
  ASSERT_FALSE(scaled.empty()) << r.out;
  ASSERT_FALSE(perfect.empty()) << r.out;  // unnamed: the file stem
  EXPECT_NE(scaled.find(" " + fixed(t_err, 4) + " "), std::string::npos) << scaled << " vs " << fixed(t_err, 4);
  EXPECT_NE(scaled.find(" " + std::to_string(segments) + " "), std::string::npos) << scaled;
  EXPECT_NE(perfect.find(" 0.0000 "), std::string::npos) << perfect;
  EXPECT_NE(r.out.find("t_err[%]"), std::string::npos);
  EXPECT_NE(r.out.find("ATE[m]"), std::string::npos);
}

TEST_F(CliEval, JsonHasTheDocumentedKeysAndValues) {
  const auto r = runCli("eval --gt " + gt + " --est " + est + " --est same=" + gt + " --json --sim3 --rpe-delta 50");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("ground_truth").at("num_poses").get<int>(), kFrames);
  EXPECT_NEAR(j.at("ground_truth").at("length_m").get<double>(), kFrames - 1, 1e-6);
  EXPECT_EQ(j.at("config").at("rpe_delta_m").get<double>(), 50.0);
  const auto& estimates = j.at("estimates");
  ASSERT_EQ(estimates.size(), 2u);
  for (const char* key : {"file", "t_err_percent", "r_err_deg_per_100m", "num_segments", "rpe_frame_trans_rmse_m",
                          "rpe_frame_rot_rmse_deg", "rpe_frame_num_pairs", "rpe_delta_trans_rmse_m",
                          "rpe_delta_rot_rmse_deg", "rpe_delta_num_pairs", "ate_rmse_m", "ate_mean_m", "ate_max_m",
                          "ate_sim3_rmse_m", "ate_sim3_scale", "per_length"})
    for (const char* name : {"run_masks", "same"}) EXPECT_TRUE(estimates.at(name).contains(key)) << name << " " << key;

  const auto& e = estimates.at("run_masks");
  int segments = 0;
  EXPECT_NEAR(e.at("t_err_percent").get<double>(), expectedScaledTErrPercent(kFrames, &segments), 1e-6);
  EXPECT_EQ(e.at("num_segments").get<int>(), segments);
  EXPECT_NEAR(e.at("r_err_deg_per_100m").get<double>(), 0.0, 1e-6);
  EXPECT_NEAR(e.at("rpe_frame_trans_rmse_m").get<double>(), 0.01, 1e-7);
  EXPECT_NEAR(e.at("rpe_delta_trans_rmse_m").get<double>(), 0.01 * 51, 1e-6);  // 51 frames beyond 50 m
  EXPECT_EQ(e.at("rpe_delta_num_pairs").get<int>(), kFrames - 51);
  EXPECT_NEAR(e.at("ate_sim3_scale").get<double>(), 1 / 1.01, 1e-9);
  EXPECT_LT(e.at("ate_sim3_rmse_m").get<double>(), 1e-6);
  ASSERT_EQ(e.at("per_length").size(), 8u);
  EXPECT_EQ(e.at("per_length")[0].at("length_m").get<double>(), 100.0);
  EXPECT_NEAR(e.at("per_length")[0].at("t_err_percent").get<double>(), 1.01, 1e-6);
  EXPECT_LT(estimates.at("same").at("t_err_percent").get<double>(), 1e-9);
}

// A 59 m sequence has no 100 m segment: the devkit figures are null and a warning says why.
// With --lengths 10,20 the segments span L + 1 frames: t_err = 1% (L + 1) / L, with 5 segments
// of 10 m (starts 0..40, f + 11 <= 59) and 4 of 20 m (starts 0..30, f + 21 <= 59).
TEST_F(CliEval, ShortSequencesUseShorterSegmentLengths) {
  kitti::writePoses(gt, line(60));
  kitti::writePoses(est, line(60, 1.01));
  const auto d = runCli("eval --gt " + gt + " --est " + est + " --json");
  ASSERT_EQ(d.exit_code, 0) << d.err;
  const auto e = nlohmann::json::parse(d.out).at("estimates").at("run_masks");
  EXPECT_TRUE(e.at("t_err_percent").is_null());
  EXPECT_EQ(e.at("num_segments").get<int>(), 0);
  EXPECT_TRUE(e.at("rpe_delta_trans_rmse_m").is_null());
  EXPECT_NE(d.err.find("shorter than the shortest segment length"), std::string::npos) << d.err;

  const auto r = runCli("eval --gt " + gt + " --est " + est + " --json --lengths 10,20");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("config").at("segment_lengths_m"), nlohmann::json::parse("[10.0, 20.0]"));
  const auto s = j.at("estimates").at("run_masks");
  EXPECT_EQ(s.at("num_segments").get<int>(), 9);
  EXPECT_NEAR(s.at("t_err_percent").get<double>(), (5 * 1.1 + 4 * 1.05) / 9, 1e-6);
  EXPECT_EQ(s.at("per_length").size(), 2u);
}

TEST_F(CliEval, RealGroundTruthAgainstItselfIsZero) {
  RIW_REQUIRE_DATA("kitti-gt-poses/poses");
  const std::string real = test::sharedData("kitti-gt-poses/poses/07.txt");
  const auto r = runCli("eval --gt " + real + " --est " + real + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto e = nlohmann::json::parse(r.out).at("estimates").at("07");
  EXPECT_GT(e.at("num_segments").get<int>(), 100);
  EXPECT_LT(e.at("t_err_percent").get<double>(), 1e-9);
  EXPECT_LT(e.at("r_err_deg_per_100m").get<double>(), 1e-5);
  EXPECT_LT(e.at("ate_rmse_m").get<double>(), 1e-9);
}

TEST_F(CliEval, PlotWritesTheThreePngs) {
  const std::string plots = dir.file("plots");
  const auto r = runCli("eval --gt " + gt + " --est " + est + " --est copy=" + gt + " --plot " + plots);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* name : {"trajectories.png", "translation_error.png", "rotation_error.png"}) {
    const cv::Mat img = cv::imread(plots + "/" + name, cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty()) << name;
    EXPECT_EQ(img.cols, 900) << name;
    // Not a blank canvas: curves and axes were drawn.
    cv::Mat gray;
    cv::extractChannel(img, gray, 0);
    EXPECT_GT(cv::countNonZero(gray < 200), 1000) << name;
  }
  size_t files = 0;
  for ([[maybe_unused]] const auto& f : fs::directory_iterator(plots)) ++files;
  EXPECT_EQ(files, 3u);  // no temporaries left behind
}

TEST_F(CliEval, DuplicateNamesAreAUsageError) {
  fs::create_directories(dir.file("a"));
  fs::copy_file(est, dir.file("a/run_masks.txt"));
  const auto r = runCli("eval --gt " + gt + " --est " + est + " --est " + dir.file("a/run_masks.txt"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("used twice"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty());
  EXPECT_EQ(runCli("eval --est " + est).exit_code, 2);                                // no --gt
  EXPECT_EQ(runCli("eval --gt " + gt + " --est " + est + " --rpe-delta -5").exit_code, 2);
}

// --- bad input: one line naming file:line, exit 1, nothing on stdout, nothing written ----------

const char* kPose = "1 0 0 0 0 1 0 0 0 0 1 0\n";

std::string poses(int n) {
  std::string s;
  for (int i = 0; i < n; ++i) s += kPose;
  return s;
}

struct BadCase {
  const char* name;
  std::string gt_text, est_text;  // est_text empty: the estimate file is missing
  std::string expected;            // substring of the one error line
};

void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

class CliEvalBadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(CliEvalBadInput, FailsWithOneLineNamingFileAndLine) {
  const BadCase& c = GetParam();
  TempDir dir;
  test::writeFile(dir.file("gt.txt"), c.gt_text);
  test::writeFile(dir.file("good.txt"), c.gt_text);
  if (!c.est_text.empty()) test::writeFile(dir.file("est.txt"), c.est_text);
  const std::string plots = dir.file("plots");
  // A valid estimate first: the bad one must still stop everything before any output.
  const auto r = runCli("eval --gt " + dir.file("gt.txt") + " --est " + dir.file("good.txt") + " --est " +
                        (c.est_text.empty() ? dir.file("missing.txt") : dir.file("est.txt")) + " --plot " + plots);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(c.expected), std::string::npos) << "stderr: " << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_FALSE(fs::exists(plots));
}

INSTANTIATE_TEST_SUITE_P(
    Cases, CliEvalBadInput,
    ::testing::Values(
        BadCase{"ElevenNumbers", poses(20), poses(2) + "1 0 0 0 0 1 0 0 0 0 1\n" + poses(17),
                "est.txt:3: expected 12 numbers, found 11"},
        BadCase{"ElevenNumbersInGroundTruth", poses(2) + "1 0 0 0 0 1 0 0 0 0 1\n", poses(3),
                "gt.txt:3: expected 12 numbers, found 11"},
        BadCase{"Nan", poses(20), poses(1) + "1 0 0 0 0 1 0 nan 0 0 1 0\n" + poses(18),
                "est.txt:2: not a finite number: 'nan'"},
        BadCase{"Infinity", poses(20), poses(4) + "1 0 0 inf 0 1 0 0 0 0 1 0\n" + poses(15),
                "est.txt:5: not a finite number: 'inf'"},
        BadCase{"Text", poses(20), poses(3) + "pose 0 0 0 0 1 0 0 0 0 1 0\n" + poses(16),
                "est.txt:4: not a finite number: 'pose'"},
        BadCase{"MissingFile", poses(20), "", "missing.txt: cannot open pose file"},
        BadCase{"FewerPoses", poses(20), poses(19), "est.txt:20: ends after 19 poses, but gt.txt has 20"},
        BadCase{"MorePoses", poses(20), poses(21), "est.txt:21: pose 21 has no ground truth (gt.txt has 20 poses)"},
        BadCase{"EmptyGroundTruth", "\n", poses(3), "gt.txt: no poses"}),
    [](const ::testing::TestParamInfo<BadCase>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace riw
