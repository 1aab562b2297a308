// `riwslam scan-stats` on real KITTI scans (kitti-mini) and on bad input.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace {

using riw::test::runCli;

TEST(CliScanStats, ReportsGroundShareAndRoughnessOfRealScans) {
  RIW_REQUIRE_DATA("kitti-mini/sequences/07");
  const auto r = runCli("scan-stats --sequence " + riw::test::sharedData("kitti-mini/sequences/07") + " --frames 2 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("frames").get<int>(), 2);
  EXPECT_GT(j.at("points_per_frame").get<double>(), 100000.0);
  // Urban KITTI 07: well under half of the points are on ground planes, which are rough at the
  // centimetre level (sensor noise, kerbs, grass) and tilted by a few degrees.
  EXPECT_GT(j.at("ground_share").get<double>(), 0.3);
  EXPECT_LT(j.at("ground_share").get<double>(), 0.55);
  EXPECT_GT(j.at("ground_rms_m").get<double>(), 0.005);
  EXPECT_LT(j.at("ground_rms_m").get<double>(), 0.03);
  EXPECT_GT(j.at("remission_ground_mean").get<double>(), 0.1);
  const auto table = runCli("scan-stats --sequence " + riw::test::sharedData("kitti-mini/sequences/07") + " --frames 1 --no-progress");
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find("ground%"), std::string::npos) << table.out;
}

TEST(CliScanStats, BadInputIsAnErrorNotACrash) {
  riw::test::TempDir dir;
  const auto missing = runCli("scan-stats --sequence " + dir.file("nope"));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("error:"), std::string::npos) << missing.err;
  EXPECT_EQ(runCli("scan-stats").exit_code, 2);  // --sequence is required
  EXPECT_EQ(runCli("scan-stats --sequence " + dir.path() + " --step 0").exit_code, 2);
}

}  // namespace
