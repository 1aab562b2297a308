// `riwslam compare` end to end on a tiny synthetic `jam` sequence generated at test time
// (none vs oracle), and on bad input.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <memory>
#include <sstream>

#include "test_support.hpp"

namespace riw {
namespace {

using test::runCli;
using test::TempDir;

class CliCompare : public ::testing::Test {
 protected:
  // One 12-frame jam sequence and one compare run shared by the tests (a few seconds each).
  static void SetUpTestSuite() {
    tmp_ = std::make_unique<TempDir>();
    synth_ = runCli("synth --out " + tmp_->path() + "/data --frames 12 --seed 3 --scenario jam --quiet");
    if (synth_.exit_code != 0) return;
    compare_ = runCli("compare --sequence " + sequence() + " --segmenters none,oracle --out " + out() +
                      " --lengths 0.5,1 --rpe-delta 1 --segmenter-option oracle:splat_radius=6 --no-progress");
  }
  static void TearDownTestSuite() { tmp_.reset(); }
  void SetUp() override {
    ASSERT_EQ(synth_.exit_code, 0) << synth_.err;
  }

  static std::string sequence() { return tmp_->path() + "/data/sequences/00"; }
  static std::string out() { return tmp_->path() + "/cmp"; }

  static std::unique_ptr<TempDir> tmp_;
  static test::CommandResult synth_, compare_;
};

std::unique_ptr<TempDir> CliCompare::tmp_;
test::CommandResult CliCompare::synth_;
test::CommandResult CliCompare::compare_;

/// The whitespace-separated fields of the first table line starting with `name` + ' '.
std::vector<std::string> tableRow(const std::string& table, const std::string& name) {
  std::istringstream in(table);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(name + " ", 0) != 0) continue;
    std::istringstream fields(line);
    std::vector<std::string> out;
    for (std::string f; fields >> f;) out.push_back(f);
    return out;
  }
  return {};
}

double number(const std::string& field) {
  size_t used = 0;
  const double v = std::stod(field, &used);
  EXPECT_EQ(used, field.size()) << field;
  return v;
}

TEST_F(CliCompare, TableListsBothSegmentersWithNumericMetrics) {
  ASSERT_EQ(compare_.exit_code, 0) << compare_.err;
  EXPECT_EQ(test::readFile(out() + "/compare.txt"), compare_.out);
  // The header names the columns in this order (each column as wide as its widest cell).
  const std::vector<std::string> header = tableRow(compare_.out, "segmenter");
  const std::vector<std::string> expected = {"segmenter", "t_err[%]", "r_err[deg/100m]", "RPE1", "t[m]", "RPE1", "r[deg]",
                                             "RPEd", "t[m]", "ATE[m]", "SA[%]", "DA[%]", "AA[%]", "SAacc[%]", "DAacc[%]",
                                             "SAcam[%]", "DAcam[%]", "SAraw[%]", "DAraw[%]", "SAfull[%]", "DAfull[%]",
                                             "ms/frame", "keyframes"};
  EXPECT_EQ(header, expected) << compare_.out;
  const nlohmann::json j = nlohmann::json::parse(test::readFile(out() + "/compare.json"));
  for (const std::string name : {"none", "oracle"}) {
    const std::vector<std::string> row = tableRow(compare_.out, name);
    // segmenter, 6 trajectory columns, SA DA AA SAacc DAacc SAcam DAcam SAraw DAraw SAfull DAfull,
    // ms/frame, keyframes
    ASSERT_EQ(row.size(), 20u) << compare_.out;
    for (size_t i = 1; i < row.size(); ++i) EXPECT_NO_THROW(number(row[i])) << name << " column " << i << ": " << row[i];
    // The table shows the JSON's numbers.
    const nlohmann::json& s = j.at("segmenters").at(name);
    EXPECT_NEAR(number(row[1]), s.at("t_err_percent").get<double>(), 1e-4);
    EXPECT_NEAR(number(row[3]), s.at("rpe_frame_trans_rmse_m").get<double>(), 1e-4);
    EXPECT_NEAR(number(row[7]), s.at("SA").get<double>(), 0.01);
    EXPECT_NEAR(number(row[8]), s.at("DA").get<double>(), 0.01);
  }
}

TEST_F(CliCompare, JsonHasMetricsPerSegmenterAndOracleRemovesMoreDynamicPoints) {
  ASSERT_EQ(compare_.exit_code, 0) << compare_.err;
  const nlohmann::json j = nlohmann::json::parse(test::readFile(out() + "/compare.json"));
  EXPECT_EQ(j.at("frames").get<int>(), 12);
  EXPECT_EQ(j.at("ground_truth").at("num_poses").get<int>(), 12);
  ASSERT_EQ(j.at("segmenters").size(), 2u);
  for (const std::string name : {"none", "oracle"}) {
    const nlohmann::json& s = j.at("segmenters").at(name);
    for (const char* key : {"t_err_percent", "r_err_deg_per_100m", "rpe_frame_trans_rmse_m", "rpe_delta_trans_rmse_m",
                            "ate_rmse_m", "SA", "DA", "AA", "SA_accumulated", "DA_accumulated", "SA_camera_view", "DA_camera_view", "mean_frame_ms"})
      EXPECT_TRUE(s.at(key).is_number()) << name << "." << key;
    EXPECT_GT(s.at("stage_mean_ms").size(), 2u);
    EXPECT_FALSE(s.at("map_frames").empty());
    const nlohmann::json& m = s.at("map_cleaned");
    EXPECT_GT(m.at("gt_static").get<size_t>(), 1000u);
    EXPECT_GT(m.at("gt_dynamic").get<size_t>(), 100u);  // the jam's moving cars are in the ground truth
    EXPECT_NEAR(s.at("SA").get<double>(), 100.0 * m.at("static_kept").get<double>() / m.at("gt_static").get<double>(), 1e-9);
    EXPECT_NEAR(s.at("DA").get<double>(),
                100.0 * m.at("dynamic_removed").get<double>() / m.at("gt_dynamic").get<double>(), 1e-9);
  }
  const nlohmann::json& none = j["segmenters"]["none"];
  const nlohmann::json& oracle = j["segmenters"]["oracle"];
  // `none` removes nothing before the OctoMap step: its accumulated map holds every moving point.
  EXPECT_EQ(none["dynamic_points"]["mask_removed"].get<int>(), 0);
  EXPECT_EQ(none["dynamic_points"]["cluster_removed"].get<int>(), 0);
  EXPECT_DOUBLE_EQ(none["DA_accumulated"].get<double>(), 0.0);
  EXPECT_GT(oracle["dynamic_points"]["mask_removed"].get<int>(), 0);
  EXPECT_GT(oracle["DA"].get<double>(), none["DA"].get<double>() + 10.0);
  EXPECT_GT(oracle["SA"].get<double>(), 95.0);
  // The camera sees a part of the scan: fewer ground-truth points, and the oracle masks remove
  // more of the moving points there than over the whole 360 degree scan.
  EXPECT_LT(oracle["map_cleaned_camera_view"]["gt_dynamic"].get<size_t>(), oracle["map_cleaned"]["gt_dynamic"].get<size_t>());
  EXPECT_GT(oracle["DA_camera_view"].get<double>(), oracle["DA"].get<double>());
  EXPECT_GT(oracle["DA_camera_view"].get<double>(), none["DA_camera_view"].get<double>());
}

TEST_F(CliCompare, WritesTheLayout) {
  ASSERT_EQ(compare_.exit_code, 0) << compare_.err;
  namespace fs = std::filesystem;
  for (const std::string name : {"none", "oracle"}) {
    const std::string dir = out() + "/" + name;
    for (const std::string f : {"/poses.txt", "/poses.report.json", "/maps/map_cleaned.pcd", "/maps/map_accumulated.pcd"})
      EXPECT_TRUE(fs::is_regular_file(dir + f)) << dir + f;
    EXPECT_EQ(nlohmann::json::parse(test::readFile(dir + "/poses.report.json")).at("segmenter"), name);
    const std::string top = out() + "/plots/map_topview_" + name + ".png";
    ASSERT_TRUE(fs::is_regular_file(top)) << top;
    EXPECT_GT(fs::file_size(top), 1000u);
  }
  // Oracle masks exist on keyframes: a few overlays.
  size_t overlays = 0;
  for (const auto& e : fs::directory_iterator(out() + "/oracle/overlays")) {
    EXPECT_EQ(e.path().filename().string().rfind("mask_", 0), 0u);
    EXPECT_GT(fs::file_size(e.path()), 1000u);
    ++overlays;
  }
  EXPECT_GE(overlays, 1u);
  for (const std::string plot : {"trajectories.png", "translation_error.png", "rotation_error.png"}) {
    const std::string p = out() + "/plots/" + plot;
    ASSERT_TRUE(fs::is_regular_file(p)) << p;
    EXPECT_GT(fs::file_size(p), 1000u);
  }
  // No temporaries of the atomic writes are left behind.
  for (const auto& e : fs::recursive_directory_iterator(out()))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
}

TEST_F(CliCompare, WithoutGroundTruthSkipsTrajectoryMetricsWithANote) {
  // A copy of the sequence without poses/00.txt.
  namespace fs = std::filesystem;
  const std::string root = tmp_->path() + "/nogt";
  fs::create_directories(root + "/sequences");
  fs::copy(sequence(), root + "/sequences/00", fs::copy_options::recursive);
  const std::string o = tmp_->path() + "/cmp_nogt";
  const auto r = runCli("compare --sequence " + root + "/sequences/00 --segmenters none --frames 0:6 --out " + o +
                        " --overlays 0 --no-progress");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("trajectory metrics skipped"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("t_err"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("SA[%]"), std::string::npos) << r.out;  // labels are there: map scores stay
  const nlohmann::json j = nlohmann::json::parse(test::readFile(o + "/compare.json"));
  EXPECT_TRUE(j.at("ground_truth").is_null());
  EXPECT_EQ(j.at("frames").get<int>(), 6);
  EXPECT_FALSE(j["segmenters"]["none"].contains("t_err_percent"));
  EXPECT_TRUE(j["segmenters"]["none"].at("SA").is_number());
  EXPECT_GT(fs::file_size(o + "/plots/trajectories.png"), 1000u);
  EXPECT_FALSE(fs::exists(o + "/plots/translation_error.png"));
  EXPECT_FALSE(fs::exists(o + "/none/overlays"));
}

// Bad input is rejected before anything runs; no sequence needed for the segmenter check.
TEST(CliCompareErrors, UnknownSegmenterIsAnErrorBeforeAnyRun) {
  TempDir tmp;
  const std::string o = tmp.path() + "/out";
  const auto r = runCli("compare --sequence " + tmp.path() + " --segmenters none,bogus --out " + o + " --no-progress");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("unknown segmenter 'bogus' (known: lidar-motion, none, oracle"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(o));
}

TEST(CliCompareErrors, MalformedOrMisaddressedSegmenterOptionIsAnError) {
  TempDir tmp;
  auto r = runCli("compare --sequence " + tmp.path() + " --segmenters none,oracle --segmenter-option oracle:splat_radius"
                  " --out " + tmp.path() + "/out --no-progress");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("expects KEY=VALUE, got 'splat_radius'"), std::string::npos) << r.err;
  r = runCli("compare --sequence " + tmp.path() + " --segmenters none --segmenter-option oracle:splat_radius=3 --out " +
             tmp.path() + "/out --no-progress");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("'oracle' is not in --segmenters"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(tmp.path() + "/out"));
}

TEST(CliCompareErrors, MissingSequenceNamesIt) {
  TempDir tmp;
  const std::string missing = tmp.path() + "/nowhere/sequences/07";
  const auto r = runCli("compare --sequence " + missing + " --out " + tmp.path() + "/out --no-progress");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("error: " + missing), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(tmp.path() + "/out"));
}

}  // namespace
}  // namespace riw
