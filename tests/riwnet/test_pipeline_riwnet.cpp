// The `riwnet` segmenter inside the visual-lidar pipeline (`riwslam run --segmenter riwnet`) on
// a short synthetic jam, with a tiny random-weight model: every keyframe is segmented when masks
// are deterministic, its masks reach the dynamic filter, a second run repeats the poses; bad
// options and model files stop the run with one line.
#include <riw/riwnet/model_io.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <fstream>

#include "riwnet_test_models.hpp"
#include "test_support.hpp"

namespace riw::riwnet {
namespace {

using ::riw::test::runCli;
using ::testing::HasSubstr;

TEST(PipelineRiWNet, SegmentsEveryKeyframeOfAJamAndItsMasksReachTheFilter) {
  setenv("OMP_WAIT_POLICY", "passive", 0);  // see test_segment_cli.cpp
  riw::test::TempDir dir;
  const auto synth = runCli("synth --out " + dir.path() + " --frames 30 --seed 11 --scenario jam --quiet");
  ASSERT_EQ(synth.exit_code, 0) << synth.err;
  // Random weights score every cell near the focal prior (0.01): with the model's own score
  // thresholds at 0 its instances pass, random masks that do remove points.
  RiWNetConfig config = test::tinyConfig();
  config.inference.score_threshold = 0;
  config.inference.update_threshold = 0;
  config.inference.max_instances = 3;
  torch::manual_seed(3);
  RiWNet net(config);
  saveModel(*net, dir.file("tiny.pt"));
  std::ofstream(dir.file("run.yaml")) << "deterministic_masks: true\n";
  const std::string seq = dir.file("sequences/00"), out = dir.file("riwnet.txt");
  // score_threshold 0: the random model's instances all count, so its masks do remove points.
  const std::string run = "run --no-progress --sequence " + seq + " --out " + out + " --config " + dir.file("run.yaml") +
                          " --segmenter riwnet --segmenter-option model=" + dir.file("tiny.pt") +
                          " --segmenter-option score_threshold=0 --segmenter-option threads=1";
  const auto r = runCli(run);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto report = nlohmann::json::parse(riw::test::readFile(dir.file("riwnet.report.json")));
  EXPECT_EQ(report["segmenter"], "riwnet");
  ASSERT_GE(report["per_keyframe"].size(), 3u);
  size_t instances = 0;
  for (const auto& k : report["per_keyframe"]) {
    EXPECT_TRUE(k["segmented"].get<bool>()) << k.dump();
    EXPECT_FALSE(k["segmentation_skipped"].get<bool>()) << k.dump();
    EXPECT_GT(k["segmentation_ms"].get<double>(), 0.0) << k.dump();
    instances += k["instances"].get<size_t>();
  }
  EXPECT_GT(instances, 0u);
  EXPECT_GT(report["dynamic_points"]["mask_removed"].get<int>(), 0);
  // deterministic_masks: a second run gives the same poses, whatever the network's speed.
  const std::string again = dir.file("again.txt");
  const std::string run2 = run.substr(0, run.find(" --out ")) + " --out " + again + run.substr(run.find(" --config "));
  ASSERT_EQ(runCli(run2).exit_code, 0);
  EXPECT_EQ(riw::test::readFile(out), riw::test::readFile(again));

  auto bad = runCli(run + " --segmenter-option colour=red");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_THAT(bad.err, HasSubstr("riwnet segmenter: unknown option 'colour'"));
  std::ofstream(dir.file("junk.pt")) << "not a model";
  bad = runCli("run --no-progress --sequence " + seq + " --out " + dir.file("x.txt") +
               " --segmenter riwnet --segmenter-option model=" + dir.file("junk.pt"));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_THAT(bad.err, HasSubstr(dir.file("junk.pt")));
}

}  // namespace
}  // namespace riw::riwnet
