// SOLOv2 inference on constructed head outputs (known masks and scores), Matrix NMS against
// hand-computed decays, and the TorchScript source surviving a save/load as an exported model.
#include <riw/core/error.hpp>
#include <riw/riwnet/postprocess.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace riw::riwnet {
namespace {

double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }
double logit(double p) { return std::log(p / (1.0 - p)); }

/// Two levels: S = 4 (stride 8) and S = 2 (stride 16); mask features 8x8 (input 32x32), E = 2.
/// Feature channel 0 is +10 on a 3x3 block (rows/cols 2..4) and -10 elsewhere; channel 1 is 1.
/// All category logits are -10 (p = 4.5e-5) until a test switches cells on.
struct Scene {
  HeadConfig config;
  HeadOutput out;
  Scene() {
    config.grids = {4, 2};
    config.strides = {8, 16};
    config.scale_ranges = {{1, 16}, {8, 64}};
    torch::Tensor features = torch::full({1, 2, 8, 8}, -10.0f);
    features[0][0].slice(0, 2, 5).slice(1, 2, 5).fill_(10.0f);
    features[0][1].fill_(1.0f);
    out.mask_features = features;
    for (const int64_t s : {4, 2}) {
      out.category.push_back(torch::full({1, 1, s, s}, -10.0f));
      out.kernels.push_back(torch::zeros({1, 2, s, s}));
    }
  }
  /// Cell (i, j) of a level scores p and has kernel (1, 0): its mask is the 3x3 block.
  void activate(size_t level, int64_t i, int64_t j, double p) {
    out.category[level][0][0][i][j] = static_cast<float>(logit(p));
    out.kernels[level][0][0][i][j] = 1.0f;
  }
};

void expectEmpty(const Instances& r) {
  EXPECT_EQ(r.masks.sizes(), (std::vector<int64_t>{0, 32, 32}));
  EXPECT_EQ(r.scores.sizes(), (std::vector<int64_t>{0}));
  EXPECT_EQ(r.labels.sizes(), (std::vector<int64_t>{0}));
  EXPECT_EQ(r.labels.scalar_type(), torch::kInt64);
}

TEST(SoloPostprocess, OneCellGivesItsMaskAndMasknessScore) {
  torch::set_num_threads(1);
  Scene scene;
  scene.activate(0, 1, 1, 0.8);
  const Instances r = SoloPostprocessor(scene.config, {}).run(scene.out);
  ASSERT_EQ(r.scores.numel(), 1);
  EXPECT_EQ(r.labels[0].item<int64_t>(), 0);
  // Category 0.8 times maskness: every pixel of the binary mask has sigmoid(10).
  EXPECT_NEAR(r.scores[0].item<double>(), 0.8 * sigmoid(10.0), 1e-6);
  // x4 bilinear (half-pixel centres): output row y samples (y + 0.5) / 4 - 0.5, so the block
  // rows 2..4 cover rows 8..19, the edge rows 8 and 19 with weight 0.625 (> 0.5); the four
  // corners get 0.625^2 = 0.39 and fall below 0.5.
  ASSERT_EQ(r.masks.sizes(), (std::vector<int64_t>{1, 32, 32}));
  const torch::Tensor expected = torch::zeros({32, 32}, torch::kBool);
  expected.slice(0, 8, 20).slice(1, 8, 20).fill_(true);
  for (const int64_t y : {8, 19})
    for (const int64_t x : {8, 19}) expected[y][x] = false;
  EXPECT_TRUE(torch::equal(r.masks[0] > 0.5, expected));
  EXPECT_NEAR(r.masks[0][8][13].item<double>(), 0.625 * sigmoid(10.0) + 0.375 * sigmoid(-10.0), 1e-6);
  EXPECT_NEAR(r.masks[0][13][13].item<double>(), sigmoid(10.0), 1e-6);
  EXPECT_NEAR(r.masks[0][0][0].item<double>(), sigmoid(-10.0), 1e-9);
}

TEST(SoloPostprocess, MasksNotLargerThanTheLevelStrideAreRemoved) {
  Scene scene;
  // The 9-pixel mask passes on level 0 (9 > stride 8) and is removed on level 1 (9 <= 16).
  scene.activate(1, 0, 0, 0.9);
  expectEmpty(SoloPostprocessor(scene.config, {}).run(scene.out));
  scene.activate(0, 2, 2, 0.8);
  const Instances r = SoloPostprocessor(scene.config, {}).run(scene.out);
  ASSERT_EQ(r.scores.numel(), 1);
  EXPECT_NEAR(r.scores[0].item<double>(), 0.8 * sigmoid(10.0), 1e-6);
}

TEST(SoloPostprocess, NothingAboveThresholdGivesEmptyResults) {
  Scene scene;
  const SoloPostprocessor post(scene.config, {});
  expectEmpty(post.run(scene.out));  // no category score above 0.1
  scene.activate(0, 1, 1, 0.8);
  InferenceConfig strict;
  strict.update_threshold = 0.9;  // survives the score threshold, not the post-NMS one
  expectEmpty(SoloPostprocessor(scene.config, strict).run(scene.out));
  InferenceConfig no_masks;
  no_masks.mask_threshold = 0.99999;  // every binary mask empty -> removed as small
  expectEmpty(SoloPostprocessor(scene.config, no_masks).run(scene.out));
}

TEST(SoloPostprocess, PeakKeepDropsALowerRightNeighbourAndMatrixNmsDecaysTheLeftOne) {
  Scene scene;
  scene.activate(0, 1, 1, 0.8);
  scene.activate(0, 1, 2, 0.7);  // its 2x2 window (ending at it) holds the 0.8: dropped
  const SoloPostprocessor post(scene.config, {});
  EXPECT_EQ(post.run(scene.out).scores.numel(), 1);
  // The reference's window only looks up and left, so a lower left neighbour survives the peak
  // keep; its mask duplicates the 0.8 one (IoU 1) and Matrix NMS decays it by exp(-2 * 1^2).
  scene.activate(0, 1, 0, 0.7);
  const Instances r = post.run(scene.out);
  ASSERT_EQ(r.scores.numel(), 2);
  EXPECT_NEAR(r.scores[0].item<double>(), 0.8 * sigmoid(10.0), 1e-6);
  EXPECT_NEAR(r.scores[1].item<double>(), 0.7 * sigmoid(10.0) * std::exp(-2.0), 1e-6);
  InferenceConfig top1;
  top1.max_instances = 1;
  EXPECT_EQ(SoloPostprocessor(scene.config, top1).run(scene.out).scores.numel(), 1);
}

torch::Tensor row(std::initializer_list<int> pixels) {
  torch::Tensor m = torch::zeros({1, 8});
  for (const int p : pixels) m[0][p] = 1.0f;
  return m;
}

TEST(MatrixNms, DuplicatesDecayIsolatedAndOtherLabelsKeepTheirScores) {
  // A {0..3} 0.9; B {2..5} 0.8 (IoU with A 2/6); C = A but label 1; D {6, 7} isolated.
  const torch::Tensor masks = torch::stack({row({0, 1, 2, 3}), row({2, 3, 4, 5}), row({0, 1, 2, 3}), row({6, 7})});
  const torch::Tensor scores = matrixNms(masks, torch::tensor({0, 0, 1, 0}, torch::kInt64), torch::tensor({0.9f, 0.8f, 0.7f, 0.6f}),
                                         torch::tensor({4.0f, 4.0f, 4.0f, 2.0f}), 2.0);
  ASSERT_EQ(scores.numel(), 4);
  EXPECT_NEAR(scores[0].item<double>(), 0.9, 1e-6);
  EXPECT_NEAR(scores[1].item<double>(), 0.8 * std::exp(-2.0 / 9.0), 1e-6);
  EXPECT_NEAR(scores[2].item<double>(), 0.7, 1e-6);
  EXPECT_NEAR(scores[3].item<double>(), 0.6, 1e-6);
}

TEST(MatrixNms, DecayIsCompensatedByTheSuppressorsOwnDecay) {
  // A {0..3}, B {2..5}, C {3..6}: IoU(A,B) = 1/3, IoU(A,C) = 1/7, IoU(B,C) = 3/5.
  // C: min(exp(-s/49) / 1, exp(-s 0.36) / exp(-s/9)) (paper Eq. 4).
  const torch::Tensor masks = torch::stack({row({0, 1, 2, 3}), row({2, 3, 4, 5}), row({3, 4, 5, 6})}).to(torch::kBool);
  const double s = 2.0;
  const torch::Tensor scores = matrixNms(masks, torch::zeros({3}, torch::kInt64), torch::tensor({0.9f, 0.8f, 0.7f}),
                                         torch::tensor({4.0f, 4.0f, 4.0f}), s);
  const double c = std::min(std::exp(-s / 49.0), std::exp(-s * 0.36) / std::exp(-s / 9.0));
  EXPECT_NEAR(scores[0].item<double>(), 0.9, 1e-6);
  EXPECT_NEAR(scores[1].item<double>(), 0.8 * std::exp(-s / 9.0), 1e-6);
  EXPECT_NEAR(scores[2].item<double>(), 0.7 * c, 1e-6);
}

TEST(MatrixNms, EmptyInputGivesEmptyScores) {
  const torch::Tensor scores = matrixNms(torch::zeros({0, 4, 4}), torch::zeros({0}, torch::kInt64), torch::zeros({0}), torch::zeros({0}));
  EXPECT_EQ(scores.numel(), 0);
  EXPECT_THROW(matrixNms(torch::zeros({2, 4, 4}), torch::zeros({1}, torch::kInt64), torch::zeros({2}), torch::zeros({2})), Error);
}

TEST(SoloPostprocess, TorchScriptSourceRunsTheSameInASavedAndReloadedModel) {
  Scene scene;
  scene.activate(0, 1, 1, 0.8);
  scene.activate(0, 1, 0, 0.7);
  torch::jit::Module exported("Exported");
  exported.define(SoloPostprocessor::torchScriptSource());
  exported.define(R"JIT(
def forward(self, category: List[Tensor], kernels: List[Tensor], mask_features: Tensor):
    return self.solo_postprocess(category, kernels, mask_features, 0, [8, 16], 0.1, 0.5, 0.05, 2.0, 500, 100)
)JIT");
  std::stringstream file;
  exported.save(file);
  torch::jit::Module loaded = torch::jit::load(file);
  const auto result = loaded.forward({scene.out.category, scene.out.kernels, scene.out.mask_features}).toTupleRef().elements();
  const Instances direct = SoloPostprocessor(scene.config, {}).run(scene.out);
  ASSERT_EQ(direct.scores.numel(), 2);
  EXPECT_TRUE(torch::equal(result[0].toTensor(), direct.masks));
  EXPECT_TRUE(torch::equal(result[1].toTensor(), direct.scores));
  EXPECT_TRUE(torch::equal(result[2].toTensor(), direct.labels));
}

TEST(SoloPostprocess, RejectsMismatchedOutputsAndConfigs) {
  Scene scene;
  const SoloPostprocessor post(scene.config, {});
  EXPECT_THROW(post.run(scene.out, 1), Error);  // batch of one
  scene.out.kernels.pop_back();
  EXPECT_THROW(post.run(scene.out), Error);
  InferenceConfig bad;
  bad.nms_pre = 0;
  EXPECT_THROW(SoloPostprocessor(scene.config, bad), Error);
}

}  // namespace
}  // namespace riw::riwnet
