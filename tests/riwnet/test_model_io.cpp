// Model files (config + weights), strict loading errors, and the TorchScript export run by the
// existing `torchscript` segmenter.
#include <riw/core/error.hpp>
#include <riw/riwnet/model_io.hpp>
#include <riw/riwnet/torchscript_segmenter.hpp>

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <fstream>
#include <random>

#include "riwnet_test_models.hpp"
#include "test_support.hpp"

namespace riw::riwnet {
namespace {

using test::randomImage;
using test::tinyConfig;

using test::errorOf;

RiWNet trainedLookingModel(RiWNetConfig c) {
  // Random weights score nothing above 0.1: keep every candidate so outputs are not empty.
  c.inference.score_threshold = 0.0;
  c.inference.update_threshold = 0.0;
  torch::manual_seed(11);
  RiWNet net(c);
  // Non-default BN statistics, so a round trip that lost buffers would show.
  torch::NoGradGuard no_grad;
  for (auto& b : net->named_buffers())
    if (b.key().find("running_mean") != std::string::npos) b.value().uniform_(-0.1, 0.1);
  net->eval();
  return net;
}

TEST(ModelIo, SaveLoadRoundTripGivesIdenticalOutputs) {
  ::riw::test::TempDir dir;
  RiWNet net = trainedLookingModel(tinyConfig());
  saveModel(*net, dir.file("m.pt"));
  RiWNet back = loadModel(dir.file("m.pt"));
  back->eval();
  EXPECT_EQ(back->config().toYaml(), net->config().toYaml());
  const torch::Tensor a = randomImage(64, 96, 1), b = randomImage(64, 96, 2);
  const Prediction p = net->predict(a, b), q = back->predict(a, b);
  ASSERT_GT(p.scores.size(0), 0);
  EXPECT_TRUE(torch::equal(p.scores, q.scores));
  EXPECT_TRUE(torch::equal(p.masks, q.masks));
  EXPECT_EQ(readModelConfig(dir.file("m.pt")).neck.channels, 32);
}

TEST(ModelIo, MismatchingArchitectureNamesTheFirstTensor) {
  ::riw::test::TempDir dir;
  RiWNet net(tinyConfig());
  saveModel(*net, dir.file("m.pt"));
  RiWNetConfig wider = tinyConfig();
  wider.backbone.width = 0.5;
  RiWNet other(wider);
  EXPECT_EQ(errorOf([&] { loadWeights(*other, dir.file("m.pt")); }),
            dir.file("m.pt") + ": tensor 'backbone.conv1.weight': expected [32, 3, 7, 7], found [16, 3, 7, 7]");
  RiWNetConfig no_pti = tinyConfig();
  no_pti.neck.pti = false;
  RiWNet smaller(no_pti);
  EXPECT_NE(errorOf([&] { loadWeights(*smaller, dir.file("m.pt")); }).find("tensor 'neck.pti.0."), std::string::npos);
}

TEST(ModelIo, FilesThatAreNotModelsGiveOneLine) {
  ::riw::test::TempDir dir;
  std::ofstream(dir.file("junk.pt")) << "not a model";
  const std::string junk = errorOf([&] { loadModel(dir.file("junk.pt")); });
  EXPECT_EQ(junk.rfind(dir.file("junk.pt") + ": not a RiWNet model file", 0), 0u) << junk;
  EXPECT_EQ(junk.find('\n'), std::string::npos);
  EXPECT_EQ(errorOf([&] { loadModel(dir.file("absent.pt")); }), dir.file("absent.pt") + ": cannot open model file");
  // A valid torch archive of something else (a plain state dict).
  RiWNet net(tinyConfig());
  saveStateDict(*net, dir.file("state.pt"));
  EXPECT_EQ(errorOf([&] { loadModel(dir.file("state.pt")); }),
            dir.file("state.pt") + ": not a RiWNet model file (no format 'riwnet' entry)");
}

TEST(ModelIo, CorruptedModelFilesLoadOrFailWithOneLineNamingTheFile) {
  // The model-file reader's fuzz test (libFuzzer would need LibTorch built with the sanitizers):
  // seeded bit flips, zeroed runs and truncations of a real model file either load (damage in
  // tensor data) or fail with one riw::Error line naming the file; nothing else may escape.
  ::riw::test::TempDir dir;
  RiWNet net(tinyConfig());
  saveModel(*net, dir.file("m.pt"));
  const std::string good = ::riw::test::readFile(dir.file("m.pt"));
  ASSERT_GT(good.size(), 1000u);
  std::mt19937 rng(5);
  const std::string path = dir.file("bad.pt");
  int refused = 0;
  for (int trial = 0; trial < 150; ++trial) {
    std::string bad = good;
    const size_t at = rng() % bad.size();
    switch (trial % 3) {
      case 0:
        for (int k = 0; k < 8; ++k) bad[(at + 997 * k) % bad.size()] ^= static_cast<char>(1 << (rng() % 8));
        break;
      case 1:
        std::fill(bad.begin() + static_cast<long>(at), bad.begin() + static_cast<long>(std::min(bad.size(), at + 64)), '\0');
        break;
      default:
        bad.resize(at);
    }
    ::riw::test::writeFile(path, bad);
    try {
      loadModel(path);
    } catch (const riw::Error& e) {
      ++refused;
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind(path, 0), 0u) << msg;  // "FILE: ..." or "FILE (config):LINE: ..."
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
  }
  EXPECT_GE(refused, 50);  // every truncation at least
}

/// BGR uint8 image from an RGB [1,3,H,W] tensor in [0,1], and back exactly as the segmenter reads it.
cv::Mat toBgr(const torch::Tensor& rgb) {
  const torch::Tensor hwc = (rgb[0].permute({1, 2, 0}) * 255).round().clamp(0, 255).to(torch::kUInt8).contiguous();
  cv::Mat m(static_cast<int>(hwc.size(0)), static_cast<int>(hwc.size(1)), CV_8UC3, hwc.data_ptr<uint8_t>());
  cv::Mat bgr;
  cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

torch::Tensor fromBgr(const cv::Mat& bgr) {
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  rgb.convertTo(rgb, CV_32FC3, 1.0 / 255.0);
  return torch::from_blob(rgb.data, {1, rgb.rows, rgb.cols, 3}).permute({0, 3, 1, 2}).clone();
}

TEST(ModelIo, TorchScriptExportRunsInTheTorchscriptSegmenterWithTheSameMasks) {
  ::riw::test::TempDir dir;
  RiWNet net = trainedLookingModel(tinyConfig());
  exportTorchScript(*net, dir.file("riwnet.ts"));
  // Frames of another size than the model's input: both paths resize in and out.
  const cv::Mat a = toBgr(randomImage(75, 110, 3)), b = toBgr(randomImage(75, 110, 4));
  TorchScriptSegmenterConfig sc;
  sc.model_path = dir.file("riwnet.ts");
  sc.score_threshold = 0.0f;
  sc.num_threads = 1;
  TorchScriptSegmenter segmenter(sc);
  const InstanceMasks scripted = segmenter.segment(a, b, {});
  const InstanceMasks native = toInstanceMasks(net->predict(fromBgr(a), fromBgr(b)), 0.0);
  ASSERT_FALSE(native.scores.empty());
  ASSERT_EQ(scripted.scores.size(), native.scores.size());
  for (const auto& [id, score] : native.scores) EXPECT_NEAR(scripted.scores.at(id), score, 1e-5) << id;
  EXPECT_LE(cv::countNonZero(scripted.ids != native.ids), 5);  // float noise at mask edges only
  // And the module's own outputs: soft masks at the configured input size.
  torch::jit::Module m = torch::jit::load(dir.file("riwnet.ts"));
  const auto out = m.forward({fromBgr(a), fromBgr(b)}).toTuple();
  EXPECT_EQ(out->elements()[0].toTensor().size(1), 64);
  EXPECT_EQ(out->elements()[0].toTensor().size(2), 96);
}

}  // namespace
}  // namespace riw::riwnet
