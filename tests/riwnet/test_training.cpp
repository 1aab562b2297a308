// Training building blocks against hand-computed values: the lr schedule, the SGD update rule
// (closed form and torch::optim::SGD), gradient clipping, the epoch-permutation batches and the
// augmentation (identity, flip, scale, colour jitter) of a pair and its mask.
#include <riw/riwnet/augment.hpp>
#include <riw/riwnet/sgd.hpp>
#include <riw/riwnet/trainer.hpp>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "test_support.hpp"

namespace riw::riwnet {
namespace {

TEST(LearningRate, WarmupThenStepDecay) {
  TrainConfig c;
  c.steps = 1200;
  c.lr = 0.01;
  c.warmup_steps = 100;
  c.warmup_ratio = 0.25;
  c.decay_at = {0.75, 11.0 / 12.0};  // steps 900 and 1100
  EXPECT_DOUBLE_EQ(learningRate(c, 0), 0.0025);
  EXPECT_DOUBLE_EQ(learningRate(c, 50), 0.01 * (1 - 0.75 * 0.5));
  EXPECT_DOUBLE_EQ(learningRate(c, 100), 0.01);
  EXPECT_DOUBLE_EQ(learningRate(c, 899), 0.01);
  EXPECT_NEAR(learningRate(c, 900), 0.001, 1e-15);
  EXPECT_NEAR(learningRate(c, 1099), 0.001, 1e-15);
  EXPECT_NEAR(learningRate(c, 1100), 0.0001, 1e-16);
}

TEST(MomentumSgd, MatchesTheClosedFormUpdate) {
  torch::Tensor p = torch::ones({1}, torch::kFloat64).requires_grad_(true);
  MomentumSgd sgd({{"p", p}}, 0.9, 0.1);
  // loss = 2p: gradient 2. Step 1: d = 2 + 0.1 * 1 = 2.1, b = 2.1, p = 1 - 0.1 * 2.1 = 0.79.
  (2 * p).sum().backward();
  sgd.step(0.1);
  EXPECT_NEAR(p.item<double>(), 0.79, 1e-12);
  // Step 2: d = 2 + 0.1 * 0.79 = 2.079, b = 0.9 * 2.1 + 2.079 = 3.969, p = 0.79 - 0.3969.
  sgd.zeroGrad();
  (2 * p).sum().backward();
  sgd.step(0.1);
  EXPECT_NEAR(p.item<double>(), 0.3931, 1e-12);
  EXPECT_NEAR(sgd.momentumBuffers().at("p").item<double>(), 3.969, 1e-12);
}

TEST(MomentumSgd, EqualsTorchOptimSgdOnAModule) {
  torch::manual_seed(3);
  torch::nn::Linear a(4, 3), b(4, 3);
  {
    torch::NoGradGuard g;
    b->weight.copy_(a->weight);
    b->bias.copy_(a->bias);
  }
  MomentumSgd ours(trainableParameters(*a), 0.9, 1e-2);
  torch::optim::SGD reference(b->parameters(), torch::optim::SGDOptions(0.05).momentum(0.9).weight_decay(1e-2));
  for (int i = 0; i < 5; ++i) {
    const torch::Tensor x = torch::randn({8, 4});
    ours.zeroGrad();
    a->forward(x).pow(2).sum().backward();
    ours.step(0.05);
    reference.zero_grad();
    b->forward(x).pow(2).sum().backward();
    reference.step();
  }
  EXPECT_TRUE(torch::allclose(a->weight, b->weight, 1e-6, 1e-7));
  EXPECT_TRUE(torch::allclose(a->bias, b->bias, 1e-6, 1e-7));
}

TEST(MomentumSgd, ClipsTheGlobalGradientNorm) {
  torch::Tensor p = torch::zeros({1}, torch::kFloat64).requires_grad_(true);
  torch::Tensor q = torch::zeros({1}, torch::kFloat64).requires_grad_(true);
  MomentumSgd sgd({{"p", p}, {"q", q}}, 0.0, 0.0);
  (3 * p + 4 * q).sum().backward();  // gradient (3, 4), norm 5
  EXPECT_DOUBLE_EQ(sgd.clipGradNorm(10), 5.0);
  EXPECT_DOUBLE_EQ(p.grad().item<double>(), 3.0);  // under the limit: unchanged
  EXPECT_DOUBLE_EQ(sgd.clipGradNorm(1), 5.0);
  EXPECT_NEAR(p.grad().item<double>(), 0.6, 1e-6);
  EXPECT_NEAR(q.grad().item<double>(), 0.8, 1e-6);
}

TEST(MomentumSgd, RejectsBuffersOfAnotherShape) {
  torch::Tensor p = torch::zeros({2}).requires_grad_(true);
  MomentumSgd sgd({{"p", p}}, 0.9, 0.0);
  EXPECT_THROW(sgd.setMomentumBuffers({{"p", torch::zeros({3})}}), Error);
  EXPECT_THROW(sgd.setMomentumBuffers({{"r", torch::zeros({2})}}), Error);
  EXPECT_NO_THROW(sgd.setMomentumBuffers({{"p", torch::ones({2})}}));
}

TEST(BatchIndices, EveryEpochVisitsEverySampleOnce) {
  const size_t n = 7;
  std::map<size_t, int> count;
  // 7 steps of 2 = 14 samples = exactly two epochs, the second straddling step 3.
  for (int64_t step = 0; step < 7; ++step)
    for (size_t i : batchIndices(n, 2, step, 11)) ++count[i];
  ASSERT_EQ(count.size(), n);
  for (const auto& [i, c] : count) EXPECT_EQ(c, 2) << i;
  EXPECT_EQ(batchIndices(n, 2, 5, 11), batchIndices(n, 2, 5, 11));  // pure function
  std::set<std::vector<size_t>> orders;
  for (uint64_t seed = 0; seed < 5; ++seed) orders.insert(batchIndices(n, 7, 0, seed));
  EXPECT_GT(orders.size(), 1u);  // the seed changes the order
}

/// A synth-dataset root with one 2-frame sequence in every variant (6 x 2 training samples;
/// subset lists all and fog).
void writeSixVariantRoot(const std::string& root) {
  namespace fs = std::filesystem;
  const std::vector<std::string> variants = {"clear", "fog", "rain", "sunset", "morning", "overcast"};
  fs::create_directories(root + "/subsets");
  std::ofstream(root + "/dataset.json") << "{}\n";
  std::ofstream list(root + "/subsets/all_train.txt"), fog_list(root + "/subsets/fog_train.txt");
  const cv::Mat image(4, 6, CV_8UC3, cv::Scalar(90, 90, 90));
  const cv::Mat mask = cv::Mat::zeros(4, 6, CV_16UC1);
  for (const std::string& v : variants) {
    const std::string dir = root + "/sequences/00/" + (v == "clear" ? "image_2" : "image_2_" + v);
    fs::create_directories(dir);
    fs::create_directories(root + "/sequences/00/moving_masks_2");
    for (const char* frame : {"000000", "000001"}) {
      cv::imwrite(dir + "/" + frame + ".png", image);
      cv::imwrite(root + "/sequences/00/moving_masks_2/" + frame + ".png", mask);
      list << "00 " << frame << " " << v << "\n";
      if (v == "fog") fog_list << "00 " << frame << " fog\n";
    }
  }
}

TEST(SamplingPool, BalancedSubsetsAreDrawnEquallyOften) {
  EXPECT_EQ(subsetOfVariant("morning"), "illumination");
  EXPECT_EQ(subsetOfVariant("fog"), "fog");
  riw::test::TempDir dir;
  writeSixVariantRoot(dir.path());
  const SegmentationDataset data = SegmentationDataset::open(dir.path());
  ASSERT_EQ(data.size(), 12u);
  const std::vector<size_t> plain = samplingPool(data, false);
  ASSERT_EQ(plain.size(), 12u);
  for (size_t i = 0; i < plain.size(); ++i) EXPECT_EQ(plain[i], i);
  // clear, fog, rain: 2 samples each, illumination 6 -> each of the first three repeated
  // round(6 / 2) = 3 times, each illumination sample once: 6 draws per subset of 24.
  std::map<std::string, size_t> draws;
  std::map<size_t, size_t> repeats;
  const std::vector<size_t> balanced = samplingPool(data, true);
  for (size_t i : balanced) {
    ++draws[subsetOfVariant(data.sample(i).variant)];
    ++repeats[i];
  }
  ASSERT_EQ(balanced.size(), 24u);
  for (const char* subset : {"clear", "fog", "rain", "illumination"}) EXPECT_EQ(draws[subset], 6u) << subset;
  for (const auto& [i, n] : repeats)
    EXPECT_EQ(n, subsetOfVariant(data.sample(i).variant) == "illumination" ? 1u : 3u) << data.sample(i).variant;
  // One subset alone: nothing to balance.
  SegmentationDatasetOptions fog_only;
  fog_only.subset = "fog";
  EXPECT_EQ(samplingPool(SegmentationDataset::open(dir.path(), fog_only), true).size(), 2u);
}

TEST(TrainConfig, BalanceSubsetsRoundTripsThroughYaml) {
  TrainConfig c;
  EXPECT_FALSE(c.balance_subsets);
  c.balance_subsets = true;
  const TrainConfig back = TrainConfig::fromYaml(ConfigReader::fromString(c.toYaml(), "t.yaml").section("train"));
  EXPECT_TRUE(back.balance_subsets);
  EXPECT_EQ(back.toYaml(), c.toYaml());
  EXPECT_THROW(TrainConfig::fromYaml(ConfigReader::fromString("train:\n  balance_subsets: maybe\n", "t.yaml").section("train")),
               Error);
}

/// A 12x8 pair: image t has a red square at (2..5, 2..5) with id 3, a blue one at (8, 1) id 7.
struct TinyPair {
  cv::Mat t = cv::Mat(8, 12, CV_8UC3, cv::Scalar(40, 80, 120));
  cv::Mat t1 = cv::Mat(8, 12, CV_8UC3, cv::Scalar(40, 80, 120));
  cv::Mat mask = cv::Mat::zeros(8, 12, CV_16UC1);
  TinyPair() {
    t(cv::Rect(2, 2, 4, 4)).setTo(cv::Scalar(0, 0, 255));
    mask(cv::Rect(2, 2, 4, 4)).setTo(3);
    t(cv::Rect(8, 1, 1, 1)).setTo(cv::Scalar(255, 0, 0));
    mask.at<uint16_t>(1, 8) = 7;
  }
};

TEST(Augment, IdentityDrawKeepsImageAndMasks) {
  const TinyPair p;
  const TrainingExample ex = applyAugment(p.t, p.t1, p.mask, AugmentDraw{}, 12, 8, 16, 12);
  ASSERT_EQ(ex.rgb_t.sizes(), (std::vector<int64_t>{3, 8, 12}));
  EXPECT_NEAR(ex.rgb_t[0][3][3].item<float>(), 1.0f, 1e-6);           // red, RGB order
  EXPECT_NEAR(ex.rgb_t[2][0][0].item<float>(), 40.0f / 255, 1e-6);    // blue channel of BGR 40
  ASSERT_EQ(ex.truth.masks.sizes(), (std::vector<int64_t>{2, 12, 16}));  // padded, ids 3 then 7
  EXPECT_EQ(ex.truth.masks[0].sum().item<int64_t>(), 16);
  EXPECT_EQ(ex.truth.masks[0][2][2].item<int>(), 1);
  EXPECT_EQ(ex.truth.masks[1][1][8].item<int>(), 1);
  EXPECT_EQ(ex.truth.masks[1].sum().item<int64_t>(), 1);
  EXPECT_EQ(ex.truth.labels.sum().item<int64_t>(), 0);
}

TEST(Augment, FlipMirrorsImagesAndMaskTogether) {
  const TinyPair p;
  AugmentDraw d;
  d.flip = true;
  const TrainingExample ex = applyAugment(p.t, p.t1, p.mask, d, 12, 8, 12, 8);
  // Pixel (x=8, y=1) goes to x = 11 - 8 = 3; the padding column would not move.
  EXPECT_EQ(ex.truth.masks[1][1][3].item<int>(), 1);
  EXPECT_NEAR(ex.rgb_t[2][1][3].item<float>(), 1.0f, 1e-6);
  EXPECT_EQ(ex.truth.masks[0][2][11 - 2].item<int>(), 1);
  EXPECT_EQ(ex.truth.masks[0][2][11 - 6].item<int>(), 0);
}

TEST(Augment, HalfScalePastesAtTheOffsetWithZerosAround) {
  const TinyPair p;
  AugmentDraw d;
  d.scale = 0.5;  // 12x8 -> 6x4 pasted at (4, 2)
  d.offset_x = 4;
  d.offset_y = 2;
  const TrainingExample ex = applyAugment(p.t, p.t1, p.mask, d, 12, 8, 12, 8);
  EXPECT_FLOAT_EQ(ex.rgb_t.index({torch::indexing::Slice(), 0, 0}).sum().item<float>(), 0.0f);  // outside: black
  // The 4x4 square at (2, 2) becomes 2x2 at (1, 1) + offset = (5, 3).
  EXPECT_EQ(ex.truth.masks[0].sum().item<int64_t>(), 4);
  EXPECT_EQ(ex.truth.masks[0][3][5].item<int>(), 1);
  EXPECT_EQ(ex.truth.masks[0][4][6].item<int>(), 1);
}

TEST(Augment, DrawsStayInsideTheirRanges) {
  AugmentConfig c;
  std::mt19937_64 rng(5);
  bool flipped = false, kept = false;
  for (int i = 0; i < 200; ++i) {
    const AugmentDraw d = drawAugment(c, 621, 188, rng);
    ASSERT_GE(d.scale, c.scale_min);
    ASSERT_LE(d.scale, c.scale_max);
    const int sw = static_cast<int>(std::lround(621 * d.scale));
    ASSERT_LE(d.offset_x, std::abs(sw - 621));
    ASSERT_LE(std::abs(d.hue), c.hue);
    ASSERT_NEAR(d.brightness, 1, c.brightness);
    (d.flip ? flipped : kept) = true;
  }
  EXPECT_TRUE(flipped && kept);
}

TEST(ColourJitter, HandComputedFactors) {
  const torch::Tensor rgb = torch::tensor({0.2f, 0.4f, 0.1f}).view({3, 1, 1}).expand({3, 2, 2}).contiguous();
  AugmentDraw d;
  d.brightness = 2;  // x2, then clamped to 1
  EXPECT_TRUE(torch::allclose(colourJitter(rgb, d), torch::tensor({0.4f, 0.8f, 0.2f}).view({3, 1, 1}).expand({3, 2, 2})));
  d = AugmentDraw{};
  d.saturation = 0;  // grey: 0.299 * 0.2 + 0.587 * 0.4 + 0.114 * 0.1 = 0.306
  EXPECT_TRUE(torch::allclose(colourJitter(rgb, d), torch::full({3, 2, 2}, 0.306f), 1e-5, 1e-6));
  d = AugmentDraw{};
  d.contrast = 0;  // a constant image equals its mean: every channel -> the grey mean
  EXPECT_TRUE(torch::allclose(colourJitter(rgb, d), torch::full({3, 2, 2}, 0.306f), 1e-5, 1e-6));
  d = AugmentDraw{};
  d.hue = 0.25;  // a hue rotation keeps luma (Y of YIQ) and leaves grey grey
  const torch::Tensor shifted = colourJitter(rgb, d);
  const auto luma = [](const torch::Tensor& x) { return (0.299 * x[0] + 0.587 * x[1] + 0.114 * x[2]).mean().item<double>(); };
  EXPECT_NEAR(luma(shifted), 0.306, 1e-5);
  EXPECT_FALSE(torch::allclose(shifted, rgb, 1e-3, 1e-3));
  const torch::Tensor grey = torch::full({3, 2, 2}, 0.5f);
  EXPECT_TRUE(torch::allclose(colourJitter(grey, d), grey, 1e-5, 1e-6));
}

TEST(Augment, RejectsMismatchedInputs) {
  const TinyPair p;
  EXPECT_THROW(applyAugment(p.t, p.t1, cv::Mat::zeros(4, 4, CV_16UC1), AugmentDraw{}, 12, 8, 12, 8), Error);
  EXPECT_THROW(applyAugment(p.t, p.t1, cv::Mat::zeros(8, 12, CV_8UC1), AugmentDraw{}, 12, 8, 12, 8), Error);
}

}  // namespace
}  // namespace riw::riwnet
