// SOLOv2 losses: focal and dice values against the formulas on constructed inputs, the batch
// loss assembled from its parts, and one optimiser step lowering it.
#include <riw/core/error.hpp>
#include <riw/riwnet/losses.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <tuple>

namespace riw::riwnet {
namespace {

double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

TEST(SoloLosses, FocalLossMatchesHandComputedValue) {
  // Two classes (target 2 = background). Row 0: class 0 positive at p = 0.5, class 1 negative at
  // p = 0.5. Row 1: background, logits 2 and -1.
  const torch::Tensor logits = torch::tensor({0.0f, 0.0f, 2.0f, -1.0f}).view({2, 2});
  const torch::Tensor targets = torch::tensor({0, 2}, torch::kInt64);
  const double alpha = 0.25, ln2 = std::log(2.0);
  auto negative = [&](double x) { const double p = sigmoid(x); return (1 - alpha) * p * p * -std::log(1 - p); };
  const double expected = (alpha * 0.25 * ln2 + negative(0.0) + negative(2.0) + negative(-1.0)) / 2.0;
  EXPECT_NEAR(focalLoss(logits, targets, 2.0).item<double>(), expected, 1e-6);
  // gamma 0, alpha 0.5: half the plain binary cross-entropy.
  const double bce = ln2 + ln2 + std::log(1 + std::exp(2.0)) + std::log(1 + std::exp(-1.0));
  EXPECT_NEAR(focalLoss(logits, targets, 1.0, 0.0, 0.5).item<double>(), 0.5 * bce, 1e-5);
  EXPECT_THROW(focalLoss(logits, torch::tensor({0, 3}, torch::kInt64), 1.0), Error);
}

TEST(SoloLosses, DiceLossMatchesHandComputedValues) {
  // Instance 0: logits 0 (p = 0.5) on target {1, 1, 0, 0}: sum pt = 1, sum p^2 = 1, sum t^2 = 2.
  // Instance 1: near-perfect prediction of the same target.
  torch::Tensor logits = torch::zeros({2, 2, 2});
  logits[1] = torch::tensor({100.0f, 100.0f, -100.0f, -100.0f}).view({2, 2});
  const torch::Tensor target = torch::tensor({1.0f, 1.0f, 0.0f, 0.0f}).view({2, 2});
  const torch::Tensor loss = diceLoss(logits, torch::stack({target, target}));
  ASSERT_EQ(loss.sizes(), (std::vector<int64_t>{2}));
  EXPECT_NEAR(loss[0].item<double>(), 1.0 - 2.0 * 1.0 / (1.001 + 2.001), 1e-6);
  EXPECT_NEAR(loss[1].item<double>(), 1.0 - 2.0 * 2.0 / (2.001 + 2.001), 1e-6);
}

TEST(SoloLosses, DynamicMasksAreTheCellKernelsTimesTheFeatures) {
  // E = 2, S = 2; cell 3's kernel is (2, -1).
  torch::Tensor kernels = torch::zeros({2, 2, 2});
  kernels[0][1][1] = 2.0f;
  kernels[1][1][1] = -1.0f;
  const torch::Tensor features = torch::arange(8, torch::kFloat32).view({2, 2, 2});
  const torch::Tensor m = dynamicMasks(kernels, torch::tensor({3}, torch::kInt64), features);
  ASSERT_EQ(m.sizes(), (std::vector<int64_t>{1, 2, 2}));
  EXPECT_TRUE(torch::allclose(m[0], 2 * features[0] - features[1]));
}

struct TinyModel {
  HeadConfig config;
  SOLOv2Head head{nullptr};
  MaskFeatureHead mask_head{nullptr};
  std::vector<torch::Tensor> feats;

  TinyModel() {
    torch::manual_seed(0);
    config.in_channels = 8;
    config.channels = 32;
    config.stacked_convs = 1;
    config.kernel_channels = 32;
    config.mask_mid_channels = 32;
    config.grids = {8, 6, 4, 3, 2};
    head = SOLOv2Head(config);
    mask_head = MaskFeatureHead(config);
    // P2..P6 of a 64x64 image.
    for (const int64_t s : {16, 8, 4, 2, 1}) feats.push_back(torch::randn({2, config.in_channels, s, s}));
  }
  HeadOutput forward() {
    HeadOutput out;
    std::tie(out.category, out.kernels) = head->forward(feats);
    out.mask_features = mask_head->forward(feats);
    return out;
  }
  std::vector<torch::Tensor> parameters() {
    auto p = head->parameters();
    for (const auto& q : mask_head->parameters()) p.push_back(q);
    return p;
  }
};

/// Image 0: a 24x24 square at rows/cols 20..43 of 64x64 (scale 24 -> level 0, S = 8: centre
/// 31.5 -> cell 3, region floor(29.1/8) = 3 .. floor(33.9/8) = 4: 4 positives). Image 1: nothing.
std::vector<std::vector<LevelTargets>> tinyTargets(const HeadConfig& config) {
  torch::Tensor mask = torch::zeros({1, 64, 64}, torch::kUInt8);
  mask.slice(1, 20, 44).slice(2, 20, 44).fill_(1);
  const GroundTruth empty{torch::zeros({0, 64, 64}, torch::kUInt8), torch::zeros({0}, torch::kInt64)};
  return {assignTargets({mask, torch::zeros({1}, torch::kInt64)}, config, 16, 16), assignTargets(empty, config, 16, 16)};
}

TEST(SoloLosses, BatchLossIsFocalPlusThreeTimesMeanDice) {
  TinyModel model;
  const auto targets = tinyTargets(model.config);
  const HeadOutput out = model.forward();
  const LossTerms loss = soloLoss(out, targets, model.config);
  ASSERT_EQ(loss.num_positive, 4);
  // Recompute from the parts: dice of level 0 of image 0, focal over all cells of both images.
  const LevelTargets& t = targets[0][0];
  const torch::Tensor dice = diceLoss(dynamicMasks(out.kernels[0][0], t.positive_index, out.mask_features[0]), t.masks);
  EXPECT_NEAR(loss.mask.item<double>(), 3.0 * dice.mean().item<double>(), 1e-5);
  std::vector<torch::Tensor> logits, labels;
  for (int64_t b = 0; b < 2; ++b)
    for (size_t l = 0; l < 5; ++l) {
      logits.push_back(out.category[l][b].reshape({-1, 1}));
      labels.push_back(targets[b][l].category.reshape({-1}));
    }
  EXPECT_NEAR(loss.category.item<double>(), focalLoss(torch::cat(logits), torch::cat(labels), 5.0).item<double>(), 1e-6);
  EXPECT_NEAR(loss.total.item<double>(), loss.category.item<double>() + loss.mask.item<double>(), 1e-6);
}

TEST(SoloLosses, NoPositivesGivesZeroMaskLossThatStillBackpropagates) {
  TinyModel model;
  const std::vector<std::vector<LevelTargets>> targets{tinyTargets(model.config)[1], tinyTargets(model.config)[1]};
  const LossTerms loss = soloLoss(model.forward(), targets, model.config);
  EXPECT_EQ(loss.num_positive, 0);
  EXPECT_EQ(loss.mask.item<double>(), 0.0);
  loss.total.backward();
  EXPECT_TRUE(model.head->named_parameters()["solo_kernel.weight"].grad().defined());
  EXPECT_TRUE(model.mask_head->named_parameters()["conv_pred.0.conv.weight"].grad().defined());
}

TEST(SoloLosses, OneOptimiserStepLowersTheLoss) {
  torch::set_num_threads(1);
  TinyModel model;
  const auto targets = tinyTargets(model.config);
  torch::optim::SGD optimiser(model.parameters(), torch::optim::SGDOptions(0.05));
  const LossTerms before = soloLoss(model.forward(), targets, model.config);
  optimiser.zero_grad();
  before.total.backward();
  optimiser.step();
  torch::NoGradGuard no_grad;
  const LossTerms after = soloLoss(model.forward(), targets, model.config);
  EXPECT_LT(after.total.item<double>(), before.total.item<double>());
  EXPECT_LT(after.category.item<double>(), before.category.item<double>());
}

TEST(SoloLosses, RejectsTargetsThatDoNotMatchTheOutput) {
  TinyModel model;
  const auto targets = tinyTargets(model.config);
  EXPECT_THROW(soloLoss(model.forward(), {targets[0]}, model.config), Error);  // batch of 2, one target list
}

}  // namespace
}  // namespace riw::riwnet
