// Visual-lidar from a standstill-free start: the synthetic highway's ego drives 2.25 m per frame
// from frame 0, beyond the photometric alignment's basin from a "no motion" guess. The second
// frame's LiDAR scan-to-scan registration seeds the motion model (Pipeline::bootstrapMotion);
// without it visual-lidar locked onto "no motion" (t_err 106 % on 200 frames, lidar 0.19 %; with
// it 0.19 %). Measured here: t_err 0.48 %, RPE1 0.074 m (105 % and 2.2 m without).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace riw {
namespace {

TEST(CliHighwayStart, VisualLidarFollowsAFastStartLikeLidarMode) {
  test::TempDir tmp;
  const auto synth = test::runCli("synth --out " + tmp.path() + " --frames 40 --seed 3 --scenario highway --quiet");
  ASSERT_EQ(synth.exit_code, 0) << synth.err;
  const std::string out = tmp.file("vl.txt");
  const auto r = test::runCli("run --no-progress --sequence " + tmp.file("sequences/00") + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto e = test::runCli("eval --gt " + tmp.file("poses/00.txt") + " --lengths 10,20,50 --json --est vl=" + out);
  ASSERT_EQ(e.exit_code, 0) << e.err;
  const auto vl = nlohmann::json::parse(e.out)["estimates"]["vl"];
  std::printf("highway, 40 frames (90 m): t_err %.4f %%, RPE1 %.4f m\n", vl["t_err_percent"].get<double>(),
              vl["rpe_frame_trans_rmse_m"].get<double>());
  EXPECT_LT(vl["t_err_percent"].get<double>(), 1.0);
  EXPECT_LT(vl["rpe_frame_trans_rmse_m"].get<double>(), 0.15);  // measured 0.074 m; the ego moves 2.25 m per frame
}

}  // namespace
}  // namespace riw
