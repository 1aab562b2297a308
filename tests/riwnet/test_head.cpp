// SOLOv2 head and mask feature branch: output shapes per level, the reference's parameter names
// and shapes (state dicts map 1:1), the category prior bias, and config validation.
#include <riw/core/error.hpp>
#include <riw/riwnet/head.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace riw::riwnet {
namespace {

HeadConfig tinyConfig(int64_t num_classes) {
  HeadConfig c;
  c.in_channels = 8;
  c.num_classes = num_classes;
  c.channels = 32;
  c.stacked_convs = 2;
  c.kernel_channels = 32;
  c.mask_mid_channels = 32;
  return c;
}

/// P2..P6 of a 64x96 image (strides 4..64; P6 rounded up like a stride-2 conv).
std::vector<torch::Tensor> pyramid(int64_t batch, int64_t channels) {
  return {torch::randn({batch, channels, 16, 24}), torch::randn({batch, channels, 8, 12}), torch::randn({batch, channels, 4, 6}),
          torch::randn({batch, channels, 2, 3}), torch::randn({batch, channels, 1, 2})};
}

TEST(SOLOv2Head, OutputShapesPerLevelForOneAndThreeClasses) {
  torch::set_num_threads(1);
  torch::NoGradGuard no_grad;
  for (const int64_t classes : {1, 3}) {
    const HeadConfig c = tinyConfig(classes);
    SOLOv2Head head(c);
    MaskFeatureHead mask_head(c);
    const auto feats = pyramid(2, c.in_channels);
    const auto [category, kernels] = head->forward(feats);
    ASSERT_EQ(category.size(), 5u);
    ASSERT_EQ(kernels.size(), 5u);
    for (size_t l = 0; l < 5; ++l) {
      const int64_t s = c.grids[l];
      EXPECT_EQ(category[l].sizes(), (std::vector<int64_t>{2, classes, s, s})) << "level " << l;
      EXPECT_EQ(kernels[l].sizes(), (std::vector<int64_t>{2, c.kernel_channels, s, s})) << "level " << l;
    }
    const torch::Tensor features = mask_head->forward(feats);
    EXPECT_EQ(features.sizes(), (std::vector<int64_t>{2, c.kernel_channels, 16, 24}));
    EXPECT_GE(features.min().item<float>(), 0.0f);  // conv_pred ends in GN + ReLU like the reference
  }
}

TEST(SOLOv2Head, CategoryBiasIsFocalPriorAndConvsAreNormalInitialised) {
  torch::NoGradGuard no_grad;
  const HeadConfig c = tinyConfig(3);
  SOLOv2Head head(c);
  const torch::Tensor bias = head->named_parameters()["solo_cate.bias"];
  ASSERT_EQ(bias.numel(), 3);
  for (int64_t k = 0; k < 3; ++k) EXPECT_NEAR(bias[k].item<double>(), -std::log(99.0), 1e-6);
  // Conv weights are N(0, 0.01) (reference init_weights); 2880 samples each.
  EXPECT_NEAR(head->named_parameters()["kernel_convs.0.conv.weight"].std().item<double>(), 0.01, 0.001);
  EXPECT_NEAR(head->named_parameters()["solo_kernel.weight"].std().item<double>(), 0.01, 0.001);
  EXPECT_EQ(head->named_parameters()["solo_kernel.bias"].abs().max().item<double>(), 0.0);
}

TEST(SOLOv2Head, ParameterNamesAndShapesFollowTheReference) {
  const HeadConfig c = tinyConfig(1);
  SOLOv2Head head(c);
  MaskFeatureHead mask_head(c);
  const auto hp = head->named_parameters();
  EXPECT_EQ(hp["kernel_convs.0.conv.weight"].sizes(), (std::vector<int64_t>{32, 8 + 2, 3, 3}));  // + CoordConv
  EXPECT_EQ(hp["cate_convs.0.conv.weight"].sizes(), (std::vector<int64_t>{32, 8, 3, 3}));
  EXPECT_EQ(hp["kernel_convs.1.gn.weight"].sizes(), (std::vector<int64_t>{32}));
  EXPECT_EQ(hp["solo_kernel.weight"].sizes(), (std::vector<int64_t>{32, 32, 3, 3}));
  EXPECT_EQ(hp["solo_cate.weight"].sizes(), (std::vector<int64_t>{1, 32, 3, 3}));
  EXPECT_FALSE(hp.contains("kernel_convs.0.conv.bias"));  // conv bias off under GroupNorm
  EXPECT_EQ(hp.size(), 2u * 2u * 3u + 4u);                // 4 ConvModules (conv, gn w, gn b) + 2 convs (w, b)
  const auto mp = mask_head->named_parameters();
  EXPECT_EQ(mp["convs_all_levels.0.conv0.conv.weight"].sizes(), (std::vector<int64_t>{32, 8, 3, 3}));
  EXPECT_EQ(mp["convs_all_levels.2.conv1.conv.weight"].sizes(), (std::vector<int64_t>{32, 32, 3, 3}));
  EXPECT_EQ(mp["convs_all_levels.3.conv0.conv.weight"].sizes(), (std::vector<int64_t>{32, 8 + 2, 3, 3}));
  EXPECT_EQ(mp["convs_all_levels.3.conv2.gn.bias"].sizes(), (std::vector<int64_t>{32}));
  EXPECT_EQ(mp["conv_pred.0.conv.weight"].sizes(), (std::vector<int64_t>{32, 32, 1, 1}));
  EXPECT_EQ(mp.size(), (1u + 1u + 2u + 3u + 1u) * 3u);  // 8 ConvModules
}

TEST(SOLOv2Head, CoordinateChannelsSpanMinusOneToOne) {
  const torch::Tensor coords = coordinateChannels(torch::zeros({2, 5, 3, 4}));
  ASSERT_EQ(coords.sizes(), (std::vector<int64_t>{2, 2, 3, 4}));
  EXPECT_FLOAT_EQ(coords[1][0][2][0].item<float>(), -1.0f);  // x along the width
  EXPECT_FLOAT_EQ(coords[1][0][0][3].item<float>(), 1.0f);
  EXPECT_NEAR(coords[0][0][1][1].item<float>(), -1.0f / 3.0f, 1e-6);
  EXPECT_FLOAT_EQ(coords[0][1][0][3].item<float>(), -1.0f);  // y along the height
  EXPECT_FLOAT_EQ(coords[0][1][1][0].item<float>(), 0.0f);
}

TEST(SOLOv2Head, RejectsChannelsNotDivisibleByGroupsAndBadInputs) {
  HeadConfig c = tinyConfig(1);
  c.channels = 48;
  EXPECT_THROW(SOLOv2Head{c}, Error);
  c = tinyConfig(1);
  c.mask_mid_channels = 20;
  EXPECT_THROW(MaskFeatureHead{c}, Error);
  c = tinyConfig(1);
  c.kernel_channels = 16;
  EXPECT_THROW(SOLOv2Head{c}, Error);
  c = tinyConfig(1);
  c.strides.pop_back();
  EXPECT_THROW(SOLOv2Head{c}, Error);
  SOLOv2Head head(tinyConfig(1));
  auto feats = pyramid(1, 8);
  feats.pop_back();
  EXPECT_THROW(head->forward(feats), Error);
  EXPECT_THROW(head->forward(pyramid(1, 4)), Error);
}

}  // namespace
}  // namespace riw::riwnet
