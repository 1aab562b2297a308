// ResNet backbone: torchvision's layout, names and parameter counts; stage shapes; frozen BN;
// state-dict round trips.
#include <riw/core/error.hpp>
#include <riw/riwnet/backbone.hpp>

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <set>
#include <string>

#include "test_support.hpp"

namespace riw::riwnet {
namespace {

int64_t parameterCount(const torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

std::set<std::string> stateNames(const torch::nn::Module& m) {
  std::set<std::string> names;
  for (const auto& item : m.named_parameters()) names.insert(item.key());
  for (const auto& item : m.named_buffers()) names.insert(item.key());
  return names;
}

std::map<std::string, torch::Tensor> stateTensors(const torch::nn::Module& m) {
  std::map<std::string, torch::Tensor> out;
  for (const auto& item : m.named_parameters()) out[item.key()] = item.value();
  for (const auto& item : m.named_buffers()) out[item.key()] = item.value();
  return out;
}

/// max |a - b| over max |b|: float rounding differs between equivalent computations.
double maxRelativeDifference(const torch::Tensor& a, const torch::Tensor& b) {
  return (a - b).abs().max().item<double>() / b.abs().max().item<double>();
}

/// Random BN statistics and affine terms, so eval-mode outputs depend on every state tensor.
void randomiseBatchNorm(torch::nn::Module& m) {
  torch::NoGradGuard no_grad;
  for (const auto& sub : m.modules(false)) {
    if (auto* bn = sub->as<torch::nn::BatchNorm2dImpl>()) {
      bn->weight.uniform_(0.5, 1.5);
      bn->bias.uniform_(-0.2, 0.2);
      bn->running_mean.uniform_(-0.1, 0.1);
      bn->running_var.uniform_(0.5, 2.0);
    }
  }
}

TEST(ResNet, StageShapesAndChannelsForEachDepth) {
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::randn({1, 3, 64, 96});
  struct Case {
    int depth;
    double width;
    std::vector<int64_t> channels;
  };
  const Case cases[] = {{18, 0.5, {32, 64, 128, 256}},   {18, 1.0, {64, 128, 256, 512}},
                        {34, 0.5, {32, 64, 128, 256}},   {50, 0.5, {128, 256, 512, 1024}},
                        {101, 0.5, {128, 256, 512, 1024}}};
  for (const Case& c : cases) {
    ResNet net(BackboneConfig{c.depth, c.width, false});
    net->eval();
    EXPECT_EQ(net->outChannels(), c.channels) << "R" << c.depth;
    const auto features = net->forward(x);
    ASSERT_EQ(features.size(), 4u);
    for (size_t s = 0; s < 4; ++s) {
      const int64_t stride = int64_t{4} << s;
      EXPECT_EQ(features[s].sizes(), (std::vector<int64_t>{1, c.channels[s], 64 / stride, 96 / stride}))
          << "R" << c.depth << " width " << c.width << " C" << s + 2;
    }
  }
}

TEST(ResNet, WidthRoundsAndKeepsAtLeastEightChannels) {
  EXPECT_EQ(ResNet(BackboneConfig{18, 0.3, false})->outChannels(), (std::vector<int64_t>{19, 38, 77, 154}));
  // Odd input sizes: each stage halves, rounding up (stride-2 convs with padding).
  torch::NoGradGuard no_grad;
  const auto f = ResNet(BackboneConfig{18, 0.125, false})->forward(torch::zeros({1, 3, 47, 155}));
  EXPECT_EQ(f[0].sizes(), (std::vector<int64_t>{1, 8, 12, 39}));
  EXPECT_EQ(f[3].sizes(), (std::vector<int64_t>{1, 64, 2, 5}));
  EXPECT_EQ(ResNet(BackboneConfig{18, 0.05, false})->outChannels(), (std::vector<int64_t>{8, 8, 13, 26}));
}

TEST(ResNet, R18NamesAndCountMatchTorchvision) {
  ResNet net(BackboneConfig{18, 1.0, false});
  // torchvision resnet18: 11,689,512 parameters, of which fc holds 512 * 1000 + 1000.
  EXPECT_EQ(parameterCount(*net), 11689512 - 513000);
  const auto names = stateNames(*net);
  EXPECT_EQ(names.size(), 120u);  // torchvision's 122 state-dict entries less fc.weight, fc.bias
  for (const char* name :
       {"conv1.weight", "bn1.weight", "bn1.bias", "bn1.running_mean", "bn1.running_var", "bn1.num_batches_tracked",
        "layer1.0.conv1.weight", "layer1.0.bn1.weight", "layer1.1.conv2.weight", "layer1.1.bn2.running_var",
        "layer2.0.downsample.0.weight", "layer2.0.downsample.1.weight", "layer2.0.downsample.1.num_batches_tracked",
        "layer3.1.bn2.bias", "layer4.0.downsample.0.weight", "layer4.1.conv2.weight"})
    EXPECT_EQ(names.count(name), 1u) << name;
  for (const char* name : {"layer1.0.downsample.0.weight", "layer1.0.conv3.weight", "fc.weight", "conv1.bias"})
    EXPECT_EQ(names.count(name), 0u) << name;
  const auto tensors = stateTensors(*net);
  EXPECT_EQ(tensors.at("conv1.weight").sizes(), (std::vector<int64_t>{64, 3, 7, 7}));
  EXPECT_EQ(tensors.at("layer2.0.downsample.0.weight").sizes(), (std::vector<int64_t>{128, 64, 1, 1}));
  EXPECT_EQ(tensors.at("layer4.1.conv2.weight").sizes(), (std::vector<int64_t>{512, 512, 3, 3}));
}

TEST(ResNet, R50NamesCountAndV15StrideMatchTorchvision) {
  ResNet net(BackboneConfig{50, 1.0, false});
  // torchvision resnet50: 25,557,032 parameters, of which fc holds 2048 * 1000 + 1000.
  EXPECT_EQ(parameterCount(*net), 25557032 - 2049000);
  const auto names = stateNames(*net);
  EXPECT_EQ(names.size(), 318u);  // torchvision's 320 less fc
  for (const char* name : {"layer1.0.conv3.weight", "layer1.0.bn3.running_mean", "layer1.0.downsample.0.weight",
                           "layer3.5.conv2.weight", "layer4.2.bn3.num_batches_tracked"})
    EXPECT_EQ(names.count(name), 1u) << name;
  EXPECT_EQ(names.count("layer1.1.downsample.0.weight"), 0u);
  const auto tensors = stateTensors(*net);
  EXPECT_EQ(tensors.at("layer1.0.conv3.weight").sizes(), (std::vector<int64_t>{256, 64, 1, 1}));
  EXPECT_EQ(tensors.at("layer2.0.conv2.weight").sizes(), (std::vector<int64_t>{128, 128, 3, 3}));
  // v1.5: the stride sits on the 3x3 conv2 (and the projection), not on the 1x1 conv1.
  const auto modules = net->named_modules();
  auto stride = [&](const std::string& name) {
    return modules[name]->as<torch::nn::Conv2dImpl>()->options.stride()->at(0);
  };
  EXPECT_EQ(stride("layer2.0.conv1"), 1);
  EXPECT_EQ(stride("layer2.0.conv2"), 2);
  EXPECT_EQ(stride("layer2.0.downsample.0"), 2);
  EXPECT_EQ(stride("layer2.1.conv2"), 1);
}

TEST(ResNet, InitialisedLikeTorchvision) {
  ResNet net(BackboneConfig{18, 0.5, false});
  const auto tensors = stateTensors(*net);
  // kaiming_normal_(fan_out, relu): std = sqrt(2 / (out * k * k)); 256 * 256 * 9 samples.
  const torch::Tensor w = tensors.at("layer4.0.conv2.weight");
  EXPECT_NEAR(w.std().item<double>(), std::sqrt(2.0 / (256 * 9)), 0.02 * std::sqrt(2.0 / (256 * 9)));
  EXPECT_NEAR(w.mean().item<double>(), 0.0, 1e-3);
  EXPECT_TRUE(torch::equal(tensors.at("layer3.1.bn1.weight"), torch::ones({128})));
  EXPECT_TRUE(torch::equal(tensors.at("layer3.1.bn1.bias"), torch::zeros({128})));
}

TEST(ResNet, FrozenBatchNormStaysInEvalAndDoesNotTrain) {
  ResNet net(BackboneConfig{18, 0.25, true});
  net->train(true);
  EXPECT_TRUE(net->is_training());
  int batch_norms = 0;
  for (const auto& m : net->modules(false)) {
    if (auto* bn = m->as<torch::nn::BatchNorm2dImpl>()) {
      ++batch_norms;
      EXPECT_FALSE(bn->is_training());
      EXPECT_FALSE(bn->weight.requires_grad());
      EXPECT_FALSE(bn->bias.requires_grad());
    } else if (auto* conv = m->as<torch::nn::Conv2dImpl>()) {
      EXPECT_TRUE(conv->is_training());
      EXPECT_TRUE(conv->weight.requires_grad());
    }
  }
  EXPECT_EQ(batch_norms, 20);
  // A training-mode forward leaves the running statistics alone.
  const torch::Tensor mean_before = stateTensors(*net).at("layer1.0.bn1.running_mean").clone();
  net->forward(torch::randn({2, 3, 32, 32}));
  EXPECT_TRUE(torch::equal(stateTensors(*net).at("layer1.0.bn1.running_mean"), mean_before));

  ResNet trainable(BackboneConfig{18, 0.25, false});
  trainable->train(true);
  trainable->forward(torch::randn({2, 3, 32, 32}));
  EXPECT_FALSE(torch::equal(stateTensors(*trainable).at("layer1.0.bn1.running_mean"), torch::zeros({16})));
}

TEST(ResNet, StateDictRoundTripGivesIdenticalOutputs) {
  test::TempDir dir;
  const std::string path = dir.file("r18.pt");
  ResNet a(BackboneConfig{18, 0.25, false});
  randomiseBatchNorm(*a);
  saveStateDict(*a, path);

  ResNet b(BackboneConfig{18, 0.25, false});
  auto tensors = readStateDict(path);
  tensors["fc.weight"] = torch::zeros({1000, 128});
  const LoadReport report = loadStateDict(*b, tensors, path);
  EXPECT_EQ(report.loaded.size(), 120u);
  EXPECT_TRUE(report.missing.empty());
  EXPECT_EQ(report.unexpected, (std::vector<std::string>{"fc.weight"}));

  a->eval();
  b->eval();
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::randn({1, 3, 64, 96});
  const auto fa = a->forward(x), fb = b->forward(x);
  for (size_t s = 0; s < 4; ++s) EXPECT_TRUE(torch::equal(fa[s], fb[s])) << "C" << s + 2;
}

TEST(ResNet, LoadingAnotherWidthNamesTheFirstMismatch) {
  ResNet net(BackboneConfig{18, 0.5, false});
  auto tensors = stateTensors(*ResNet(BackboneConfig{18, 0.5, false}));
  tensors["layer1.0.conv1.weight"] = torch::zeros({64, 64, 3, 3});
  try {
    loadStateDict(*net, tensors, "r18.pth");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "r18.pth: tensor 'layer1.0.conv1.weight': expected [32, 32, 3, 3], found [64, 64, 3, 3]");
  }
}

TEST(ResNet, FusedBatchNormGivesTheSameOutputsWithoutBatchNormLayers) {
  for (const int depth : {18, 50}) {
    ResNet net(BackboneConfig{depth, 0.25, false});
    randomiseBatchNorm(*net);
    net->eval();
    torch::NoGradGuard no_grad;
    const torch::Tensor x = torch::randn({1, 3, 64, 96});
    const auto before = net->forward(x);
    net->fuseBatchNorm();
    EXPECT_TRUE(net->batchNormFused());
    const auto after = net->forward(x);
    for (size_t s = 0; s < 4; ++s)
      EXPECT_LT(maxRelativeDifference(after[s], before[s]), 1e-5) << "R" << depth << " C" << s + 2;
    for (const auto& m : net->modules(false)) EXPECT_EQ(m->as<torch::nn::BatchNorm2dImpl>(), nullptr);
    const auto names = stateNames(*net);
    EXPECT_EQ(names.count("conv1.bias"), 1u);
    EXPECT_EQ(names.count("layer2.0.downsample.0.bias"), 1u);
    EXPECT_EQ(names.count("bn1.weight"), 0u);
    EXPECT_EQ(names.count("layer2.0.downsample.1.weight"), 0u);
    EXPECT_THROW(net->train(true), Error);
  }
}

TEST(ResNet, ChannelsLastIsALayoutOnly) {
  ResNet nhwc(BackboneConfig{18, 0.25, false, true});
  ResNet nchw(BackboneConfig{18, 0.25, false, false});
  randomiseBatchNorm(*nhwc);
  loadStateDict(*nchw, stateTensors(*nhwc), "memory");
  EXPECT_TRUE(stateTensors(*nhwc).at("layer1.0.conv1.weight").is_contiguous(torch::MemoryFormat::ChannelsLast));
  EXPECT_TRUE(stateTensors(*nchw).at("layer1.0.conv1.weight").is_contiguous());
  nhwc->eval();
  nchw->eval();
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::randn({2, 3, 40, 72});
  const auto a = nhwc->forward(x), b = nchw->forward(x);
  for (size_t s = 0; s < 4; ++s) {
    EXPECT_TRUE(a[s].is_contiguous()) << s;  // NHWC inside, NCHW outside
    EXPECT_LT(maxRelativeDifference(a[s], b[s]), 1e-5) << "C" << s + 2;
  }
}

TEST(ResNet, RejectsBadConfigAndInput) {
  EXPECT_THROW(ResNet(BackboneConfig{20, 0.5, false}), Error);
  EXPECT_THROW(ResNet(BackboneConfig{152, 0.5, false}), Error);
  EXPECT_THROW(ResNet(BackboneConfig{18, 0.0, false}), Error);
  ResNet net(BackboneConfig{18, 0.125, false});
  EXPECT_THROW(net->forward(torch::zeros({1, 1, 32, 32})), Error);
}

}  // namespace
}  // namespace riw::riwnet
