// ConvLSTM cell against the LSTM equations evaluated by hand per pixel (1x1 kernel, set weights).
#include <riw/core/error.hpp>
#include <riw/riwnet/conv_lstm.hpp>

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

namespace riw::riwnet {
namespace {

double sigmoid(double z) { return 1.0 / (1.0 + std::exp(-z)); }

// One input channel, one hidden channel, 1x1 kernel: gate k = wx[k] x + wh[k] h + b[k], k in i,f,o,g.
constexpr double kWx[4] = {0.5, -1.0, 2.0, 1.5};
constexpr double kWh[4] = {-0.5, 0.75, 1.0, -2.0};
constexpr double kB[4] = {0.1, 1.0, -0.3, 0.2};

struct Scalar {
  double h, c;
};
Scalar lstmStep(double x, Scalar s) {
  auto gate = [&](int k) { return kWx[k] * x + kWh[k] * s.h + kB[k]; };
  const double i = sigmoid(gate(0)), f = sigmoid(gate(1)), o = sigmoid(gate(2)), g = std::tanh(gate(3));
  const double c = f * s.c + i * g;
  return {o * std::tanh(c), c};
}

ConvLSTMCell handSetCell() {
  ConvLSTMCell cell(1, 1, 1);
  torch::NoGradGuard no_grad;
  auto params = cell->named_parameters();
  torch::Tensor& w = *params.find("conv.weight");  // [4, 2, 1, 1]: columns x, h
  torch::Tensor& b = *params.find("conv.bias");
  for (int k = 0; k < 4; ++k) {
    w[k][0][0][0] = kWx[k];
    w[k][1][0][0] = kWh[k];
    b[k] = kB[k];
  }
  return cell;
}

TEST(ConvLSTMCell, OneStepFromZeroMatchesTheGates) {
  ConvLSTMCell cell = handSetCell();
  const torch::Tensor x = torch::tensor({0.5f, -1.0f, 2.0f}).view({1, 1, 1, 3});
  const auto [h, c] = cell->forward(x, {});
  ASSERT_EQ(h.sizes(), x.sizes());
  ASSERT_EQ(c.sizes(), x.sizes());
  for (int w = 0; w < 3; ++w) {
    const Scalar expected = lstmStep(x[0][0][0][w].item<double>(), {0.0, 0.0});
    EXPECT_NEAR(h[0][0][0][w].item<double>(), expected.h, 1e-6) << w;
    EXPECT_NEAR(c[0][0][0][w].item<double>(), expected.c, 1e-6) << w;
  }
}

TEST(ConvLSTMCell, TwoStepsCarryTheState) {
  ConvLSTMCell cell = handSetCell();
  const torch::Tensor x1 = torch::tensor({0.5f, -1.0f}).view({1, 1, 1, 2});
  const torch::Tensor x2 = torch::tensor({-0.25f, 1.5f}).view({1, 1, 1, 2});
  const auto state1 = cell->forward(x1, {});
  const auto [h2, c2] = cell->forward(x2, state1);
  for (int w = 0; w < 2; ++w) {
    const Scalar s1 = lstmStep(x1[0][0][0][w].item<double>(), {0.0, 0.0});
    const Scalar s2 = lstmStep(x2[0][0][0][w].item<double>(), s1);
    EXPECT_NEAR(h2[0][0][0][w].item<double>(), s2.h, 1e-6) << w;
    EXPECT_NEAR(c2[0][0][0][w].item<double>(), s2.c, 1e-6) << w;
  }
}

TEST(ConvLSTMCell, ZeroStateEqualsExplicitZeros) {
  ConvLSTMCell cell(3, 4, 3);
  const torch::Tensor x = torch::randn({2, 3, 5, 6});
  const torch::Tensor zeros = torch::zeros({2, 4, 5, 6});
  const auto [h0, c0] = cell->forward(x, {});
  const auto [h1, c1] = cell->forward(x, {zeros, zeros});
  EXPECT_EQ(h0.sizes(), zeros.sizes());
  EXPECT_TRUE(torch::allclose(h0, h1, 1e-5, 1e-6));
  EXPECT_TRUE(torch::allclose(c0, c1, 1e-5, 1e-6));
  EXPECT_GT(h0.abs().max().item<float>(), 0.0f);
}

TEST(ConvLSTMCell, GradientsReachTheWholeKernelThroughTwoSteps) {
  ConvLSTMCell cell(2, 3, 3);
  const torch::Tensor x = torch::randn({1, 2, 4, 4});
  const auto s1 = cell->forward(x, {});
  const auto s2 = cell->forward(x, s1);
  s2.first.sum().backward();
  const torch::Tensor grad = cell->named_parameters()["conv.weight"].grad();
  ASSERT_TRUE(grad.defined());
  EXPECT_GT(grad.narrow(1, 0, 2).abs().sum().item<float>(), 0.0f);  // x half
  EXPECT_GT(grad.narrow(1, 2, 3).abs().sum().item<float>(), 0.0f);  // h half (second step)
}

TEST(ConvLSTMCell, RejectsBadConfigAndState) {
  EXPECT_THROW(ConvLSTMCell(1, 1, 2), Error);
  EXPECT_THROW(ConvLSTMCell(0, 1, 3), Error);
  ConvLSTMCell cell(2, 3, 3);
  const torch::Tensor x = torch::zeros({1, 2, 4, 4});
  EXPECT_THROW(cell->forward(x, {torch::zeros({1, 3, 4, 4}), torch::Tensor()}), Error);
  EXPECT_THROW(cell->forward(x, {torch::zeros({1, 3, 4, 5}), torch::zeros({1, 3, 4, 5})}), Error);
  EXPECT_THROW(cell->forward(torch::zeros({1, 3, 4, 4}), {}), Error);
}

}  // namespace
}  // namespace riw::riwnet
