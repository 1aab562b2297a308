// CBAM gates and FcaNet's multi-spectral attention against hand computations with set weights.
#include <riw/core/error.hpp>
#include <riw/riwnet/attention.hpp>

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

namespace riw::riwnet {
namespace {

double sigmoid(double z) { return 1.0 / (1.0 + std::exp(-z)); }

torch::Tensor& param(torch::nn::Module& m, const std::string& name) {
  torch::Tensor* p = m.named_parameters().find(name);
  if (p == nullptr) p = m.named_buffers().find(name);
  if (p == nullptr) throw std::runtime_error("no tensor " + name);
  return *p;
}

void set(torch::nn::Module& m, const std::string& name, const torch::Tensor& value) {
  torch::NoGradGuard no_grad;
  param(m, name).copy_(value.view(param(m, name).sizes()));
}

TEST(ChannelAttention, MatchesHandComputationWithSharedMlp) {
  ChannelAttention ca(2, 16);  // hidden max(2 / 16, 1) = 1
  set(*ca, "mlp.1.weight", torch::tensor({1.0f, 1.0f}));
  set(*ca, "mlp.1.bias", torch::tensor({-1.5f}));
  set(*ca, "mlp.3.weight", torch::tensor({2.0f, -1.0f}));
  set(*ca, "mlp.3.bias", torch::tensor({0.5f, 0.25f}));
  // Item 0: ch0 = [1, 3] (mean 2, max 3), ch1 = [-2, 0] (mean -1, max 0).
  //   avg: relu(2 - 1 - 1.5) = 0 -> [0.5, 0.25];  max: relu(3 + 0 - 1.5) = 1.5 -> [3.5, -1.25]
  //   sum [4, -1].
  // Item 1: ch0 = [0, 0], ch1 = [4, 2] (mean 3, max 4).
  //   avg: relu(0 + 3 - 1.5) = 1.5 -> [3.5, -1.25];  max: relu(0 + 4 - 1.5) = 2.5 -> [5.5, -2.25]
  //   sum [9, -3.5].
  const torch::Tensor x = torch::tensor({1.0f, 3.0f, -2.0f, 0.0f, 0.0f, 0.0f, 4.0f, 2.0f}).view({2, 2, 1, 2});
  const torch::Tensor y = ca->forward(x);
  const double logits[2][2] = {{4.0, -1.0}, {9.0, -3.5}};
  ASSERT_EQ(y.sizes(), x.sizes());
  for (int b = 0; b < 2; ++b)
    for (int c = 0; c < 2; ++c)
      for (int w = 0; w < 2; ++w)
        EXPECT_NEAR(y[b][c][0][w].item<double>(), x[b][c][0][w].item<double>() * sigmoid(logits[b][c]), 1e-6)
            << b << c << w;
}

TEST(SpatialAttention, MatchesHandComputationWithMaxThenMeanOrder) {
  SpatialAttention sa;
  sa->eval();  // BN with running stats 0 / 1, weight 1, bias 0: z / sqrt(1 + 1e-5)
  torch::Tensor kernel = torch::zeros({1, 2, 7, 7});
  kernel[0][0][3][3] = 2.0f;   // channel max at the same pixel
  kernel[0][1][3][4] = -1.0f;  // channel mean one pixel to the right (zero beyond the border)
  set(*sa, "spatial.conv.weight", kernel);
  const torch::Tensor x = torch::tensor({1.0f, -2.0f, 0.5f, 3.0f, 0.0f, -1.0f,    // channel 0, 2x3
                                         -1.0f, 4.0f, 0.5f, -3.0f, 2.0f, 1.0f})  // channel 1
                              .view({1, 2, 2, 3});
  const torch::Tensor y = sa->forward(x);
  ASSERT_EQ(y.sizes(), x.sizes());
  auto at = [&](int c, int h, int w) { return x[0][c][h][w].item<double>(); };
  for (int h = 0; h < 2; ++h) {
    for (int w = 0; w < 3; ++w) {
      const double max_here = std::max(at(0, h, w), at(1, h, w));
      const double mean_right = w + 1 < 3 ? 0.5 * (at(0, h, w + 1) + at(1, h, w + 1)) : 0.0;
      const double scale = sigmoid((2.0 * max_here - mean_right) / std::sqrt(1.0 + 1e-5));
      for (int c = 0; c < 2; ++c) EXPECT_NEAR(y[0][c][h][w].item<double>(), at(c, h, w) * scale, 1e-6) << c << h << w;
    }
  }
}

TEST(CBAM, ReferenceNamesAndGatesComposeChannelThenSpatial) {
  CBAM cbam(32);
  const auto names = cbam->named_parameters();
  for (const char* name : {"ChannelGate.mlp.1.weight", "ChannelGate.mlp.1.bias", "ChannelGate.mlp.3.weight",
                           "ChannelGate.mlp.3.bias", "SpatialGate.spatial.conv.weight", "SpatialGate.spatial.bn.weight",
                           "SpatialGate.spatial.bn.bias"})
    EXPECT_NE(names.find(name), nullptr) << name;
  EXPECT_EQ(names.size(), 7u);  // the spatial conv has no bias
  EXPECT_EQ(param(*cbam, "ChannelGate.mlp.1.weight").sizes(), (std::vector<int64_t>{2, 32}));
  EXPECT_NE(cbam->named_buffers().find("SpatialGate.spatial.bn.running_mean"), nullptr);

  // All-zero gates: each scales by sigmoid(0) = 1/2, so CBAM(x) = x / 4.
  cbam->eval();
  for (auto& p : cbam->parameters()) {
    torch::NoGradGuard no_grad;
    p.zero_();
  }
  set(*cbam, "SpatialGate.spatial.bn.weight", torch::ones({1}));
  const torch::Tensor x = torch::randn({2, 32, 5, 7});
  const torch::Tensor y = cbam->forward(x);
  ASSERT_EQ(y.sizes(), x.sizes());
  EXPECT_TRUE(torch::allclose(y, x * 0.25, 1e-6, 1e-7));
}

TEST(DctFilters, EntriesMatchTheClosedForm) {
  const torch::Tensor f = dctFilters(4, 6, {{0, 0}, {1, 2}}, 4);
  ASSERT_EQ(f.sizes(), (std::vector<int64_t>{4, 4, 6}));
  EXPECT_EQ(f.scalar_type(), torch::kFloat32);
  // (0, 0): constant 1 / sqrt(4 * 6) on channels 0 and 1.
  EXPECT_TRUE(torch::allclose(f.narrow(0, 0, 2), torch::full({2, 4, 6}, 1.0 / std::sqrt(24.0)), 0, 1e-7));
  // (1, 2) at h = 1, w = 3: B(1,1,4) = sqrt(2/4) cos(3 pi / 8) = 0.2705980501,
  // B(2,3,6) = sqrt(2/6) cos(7 pi / 6) = -1/2 exactly; product -0.1352990250.
  EXPECT_NEAR(f[2][1][3].item<double>(), -0.1352990250, 1e-7);
  EXPECT_NEAR(f[3][1][3].item<double>(), -0.1352990250, 1e-7);
  // h = 0, w = 0: sqrt(2/4) cos(pi / 8) * sqrt(2/6) cos(pi / 6) = 0.6532814824 * 0.5 = 0.3266407412.
  EXPECT_NEAR(f[2][0][0].item<double>(), 0.3266407412, 1e-7);
  // h = 2, w = 0: cos(5 pi / 8) = -cos(3 pi / 8): -0.2705980501 * 0.5.
  EXPECT_NEAR(f[3][2][0].item<double>(), -0.1352990250, 1e-7);
}

TEST(DctFilters, SevenBySevenBasisIsOrthonormal) {
  std::vector<std::pair<int, int>> all;
  for (int u = 0; u < 7; ++u)
    for (int v = 0; v < 7; ++v) all.emplace_back(u, v);
  const torch::Tensor f = dctFilters(7, 7, all, 49).view({49, 49}).to(torch::kFloat64);
  EXPECT_TRUE(torch::allclose(f.matmul(f.t()), torch::eye(49, torch::kFloat64), 0, 1e-6));
}

TEST(DctFilters, RejectsBadGroupsAndFrequencies) {
  EXPECT_THROW(dctFilters(7, 7, {{0, 0}, {1, 1}, {2, 2}}, 16), Error);
  EXPECT_THROW(dctFilters(7, 7, {{7, 0}}, 16), Error);
  EXPECT_THROW(dctFilters(7, 7, {}, 16), Error);
}

TEST(Top16Frequencies, MatchFcaNetAndScaleWithTheGrid) {
  const std::vector<std::pair<int, int>> top16 = {{0, 0}, {0, 1}, {6, 0}, {0, 5}, {0, 2}, {1, 0}, {1, 2}, {4, 0},
                                                  {5, 0}, {1, 6}, {3, 0}, {0, 4}, {0, 6}, {0, 3}, {3, 5}, {2, 2}};
  EXPECT_EQ(top16Frequencies(7, 7), top16);
  const auto doubled = top16Frequencies(14, 14);
  const auto mixed = top16Frequencies(14, 27);  // scales 2 and 27 / 7 = 3
  for (size_t i = 0; i < 16; ++i) {
    EXPECT_EQ(doubled[i], std::make_pair(2 * top16[i].first, 2 * top16[i].second));
    EXPECT_EQ(mixed[i], std::make_pair(2 * top16[i].first, 3 * top16[i].second));
  }
  EXPECT_THROW(top16Frequencies(6, 20), Error);
}

TEST(MultiSpectralAttention, ConstantInputMatchesHandComputation) {
  MultiSpectralAttention fca(16, 7, 7, 16);  // 16 groups of one channel; hidden 1
  EXPECT_NE(fca->named_buffers().find("dct_layer.weight"), nullptr);
  EXPECT_EQ(fca->named_parameters().size(), 2u);  // fc.0.weight, fc.2.weight (no biases)
  set(*fca, "fc.0.weight", torch::ones({16}));
  torch::Tensor out_weights = torch::arange(16, torch::kFloat32).sub(8).div(10);  // w_c = (c - 8) / 10
  set(*fca, "fc.2.weight", out_weights);
  // A constant a: only the (0, 0) filter (channel 0, value 1/7) sees it: y_0 = 49 a / 7 = 7a, the
  // other frequencies sum to 0. hidden = relu(7a); out_c = sigmoid(w_c * relu(7a)).
  for (const double a : {0.5, -0.5}) {
    for (const int64_t size : {7, 14}) {  // 14x14 is average-pooled to the 7x7 grid first
      const torch::Tensor x = torch::full({1, 16, size, size}, a);
      const torch::Tensor y = fca->forward(x);
      ASSERT_EQ(y.sizes(), x.sizes());
      for (int c = 0; c < 16; ++c) {
        const double expected = a * sigmoid((c - 8) / 10.0 * std::max(7.0 * a, 0.0));
        EXPECT_NEAR(y[0][c][size - 1][0].item<double>(), expected, 1e-6) << "a " << a << " size " << size << " c " << c;
      }
    }
  }
}

TEST(MultiSpectralAttention, ABasisImageSelectsItsFrequencyGroup) {
  MultiSpectralAttention fca(32, 7, 7, 16);  // groups of two channels; hidden 2
  // Every channel shows the pattern of pair 3, (0, 5): by orthonormality y = 1 on channels 6, 7
  // (group 3) and 0 elsewhere.
  const torch::Tensor pattern = dctFilters(7, 7, {{0, 5}}, 1);
  const torch::Tensor x = pattern.expand({32, 7, 7}).unsqueeze(0).contiguous();
  torch::Tensor first = torch::zeros({2, 32});
  first[0][6] = 2.0f;  // hidden_0 = relu(2 * y_6) = 2, hidden_1 = relu(-y_7) = 0
  first[1][7] = -1.0f;
  set(*fca, "fc.0.weight", first);
  torch::Tensor second = torch::zeros({32, 2});
  for (int c = 0; c < 32; ++c) second[c][0] = 0.1f * static_cast<float>(c);  // out_c = sigmoid(0.2 c)
  second[5][1] = 100.0f;  // multiplies hidden_1 = 0
  set(*fca, "fc.2.weight", second);
  const torch::Tensor y = fca->forward(x);
  for (int c = 0; c < 32; ++c)
    EXPECT_TRUE(torch::allclose(y[0][c], x[0][c] * sigmoid(0.2 * c), 1e-5, 1e-6)) << c;
}

TEST(MultiSpectralAttention, RejectsChannelsNotDivisibleBy16) {
  EXPECT_THROW(MultiSpectralAttention(24, 7, 7), Error);
  EXPECT_THROW(MultiSpectralAttention(32, 5, 7), Error);
  MultiSpectralAttention fca(32, 7, 7);
  EXPECT_THROW(fca->forward(torch::zeros({1, 16, 7, 7})), Error);
}

}  // namespace
}  // namespace riw::riwnet
