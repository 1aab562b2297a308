// Issue goal: on a static synthetic route the visual-lidar pipeline is no worse than lidar mode.
// 120 frames (~80 m) of the seed-21 urban loop without moving cars, both modes, KITTI metric on
// 20 and 50 m segments. Measured: visual-lidar 0.058 %, lidar 0.057 % (keyframes every 2.0 m
// instead of 1.5 m: visual-lidar 0.069 %).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace riw {
namespace {

TEST(CliStaticRoute, VisualLidarIsNoWorseThanLidarMode) {
  test::TempDir tmp;
  const auto synth =
      test::runCli("synth --out " + tmp.path() + " --frames 120 --seed 21 --scenario urban --moving 0 --quiet");
  ASSERT_EQ(synth.exit_code, 0) << synth.err;
  const std::string seq = tmp.file("sequences/00");
  std::string eval_args = "eval --gt " + tmp.file("poses/00.txt") + " --lengths 20,50 --json";
  for (const char* mode : {"lidar", "visual-lidar"}) {
    const std::string out = tmp.file(std::string(mode) + ".txt");
    const auto r = test::runCli(std::string("run --no-progress --sequence ") + seq + " --mode " + mode + " --out " + out);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    eval_args += std::string(" --est ") + mode + "=" + out;
  }
  const auto e = test::runCli(eval_args);
  ASSERT_EQ(e.exit_code, 0) << e.err;
  const auto estimates = nlohmann::json::parse(e.out)["estimates"];
  const double lidar = estimates["lidar"]["t_err_percent"], visual = estimates["visual-lidar"]["t_err_percent"];
  std::printf("static urban, 120 frames: t_err visual-lidar %.4f %%, lidar %.4f %%\n", visual, lidar);
  EXPECT_LT(lidar, 0.2);
  // "No worse", with 10 % for threading noise in the solvers.
  EXPECT_LT(visual, 1.1 * lidar);
}

}  // namespace
}  // namespace riw
