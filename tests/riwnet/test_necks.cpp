// Necks: P2..P6 shapes for every neck and RiWFPN switch, FPN's sums by hand, module layout.
#include <riw/riwnet/necks.hpp>

#include <gtest/gtest.h>

#include <set>

namespace riw::riwnet {
namespace {

/// C2..C5 of a 64x96 image (strides 4..32) with the given channels.
std::vector<torch::Tensor> pyramid(const std::vector<int64_t>& channels) {
  std::vector<torch::Tensor> c;
  for (size_t i = 0; i < channels.size(); ++i) {
    const int64_t s = int64_t{4} << i;
    c.push_back(torch::randn({2, channels[i], 64 / s, 96 / s}));
  }
  return c;
}

void expectPyramidShapes(const std::vector<torch::Tensor>& p, int64_t channels) {
  ASSERT_EQ(p.size(), 5u);
  const int64_t h[5] = {16, 8, 4, 2, 1}, w[5] = {24, 12, 6, 3, 2};
  for (size_t i = 0; i < 5; ++i) EXPECT_EQ(p[i].sizes(), (std::vector<int64_t>{2, channels, h[i], w[i]})) << "P" << i + 2;
}

std::set<std::string> childNames(torch::nn::Module& m) {
  std::set<std::string> names;
  for (const auto& c : m.named_children()) names.insert(c.key());
  return names;
}

TEST(Necks, EveryNeckAndSwitchCombinationGivesP2ToP6) {
  torch::manual_seed(0);
  torch::NoGradGuard no_grad;
  const std::vector<int64_t> in{16, 32, 64, 128};
  const auto c = pyramid(in);
  for (const std::string& type : neckNames()) {
    NeckConfig cfg;
    cfg.type = type;
    cfg.channels = 32;
    cfg.fca_height = 14, cfg.fca_width = 21;
    if (type != "riwfpn") {
      expectPyramidShapes(makeNeck(cfg, in)->forward(c), 32);
      continue;
    }
    for (int mask = 0; mask < 8; ++mask) {
      cfg.pti = mask & 1, cfg.arm = mask & 2, cfg.bpa = mask & 4;
      SCOPED_TRACE("riwfpn pti " + std::to_string(cfg.pti) + " arm " + std::to_string(cfg.arm) + " bpa " + std::to_string(cfg.bpa));
      auto neck = makeNeck(cfg, in);
      expectPyramidShapes(neck->forward(c), 32);
      const auto names = childNames(*neck);
      EXPECT_EQ(names.count("pti"), cfg.pti ? 1u : 0u);
      EXPECT_EQ(names.count("cbam") + names.count("fca"), cfg.arm ? 2u : 0u);
      EXPECT_EQ(names.count("downsample_convs") + names.count("pafpn_convs"), cfg.bpa ? 2u : 0u);
    }
  }
}

TEST(Necks, RiwFpnPlacesTwoPatchMatchingBlocksFourCbamsAndFcaNetOnC2) {
  NeckConfig cfg;
  cfg.channels = 32;
  cfg.fca_height = 14, cfg.fca_width = 21;
  auto neck = makeNeck(cfg, {16, 32, 64, 128});
  const auto modules = neck->named_modules("", false);
  for (const char* name : {"pti.0", "pti.1", "cbam.0", "cbam.1", "cbam.2", "cbam.3", "fca", "fuse_convs.2"})
    EXPECT_TRUE(modules.contains(name)) << name;
  EXPECT_FALSE(modules.contains("pti.2"));  // none into C2
  // The C4 -> C3 block takes its keys subsampled 2x by default.
  EXPECT_EQ(cfg.pti_key_stride_c4, 2);
}

/// With identity laterals and centre-tap output convs FPN is plain arithmetic:
/// P5 = C5, P4 = C4 + up(P5), ..., P6 = P5 subsampled by 2.
TEST(Necks, FpnTopDownSumsByHand) {
  NeckConfig cfg;
  cfg.type = "fpn";
  cfg.channels = 2;
  auto neck = makeNeck(cfg, {2, 2, 2, 2});
  torch::NoGradGuard no_grad;
  for (auto& p : neck->named_parameters()) {
    p.value().zero_();
    if (p.key().find("weight") == std::string::npos) continue;
    const int64_t k = p.value().size(2);
    for (int64_t ch = 0; ch < 2; ++ch) p.value()[ch][ch][k / 2][k / 2] = 1.0;
  }
  const auto c = pyramid({2, 2, 2, 2});
  const auto p = neck->forward(c);
  const auto up = [](const torch::Tensor& x) { return x.repeat_interleave(2, 2).repeat_interleave(2, 3); };
  EXPECT_TRUE(torch::allclose(p[3], c[3]));
  EXPECT_TRUE(torch::allclose(p[2], c[2] + up(c[3])));
  EXPECT_TRUE(torch::allclose(p[1], c[1] + up(c[2] + up(c[3]))));
  EXPECT_TRUE(torch::allclose(p[4], c[3].index({torch::indexing::Slice(), torch::indexing::Slice(),
                                                torch::indexing::Slice(0, torch::indexing::None, 2),
                                                torch::indexing::Slice(0, torch::indexing::None, 2)})));
}

TEST(Necks, UnknownNameIsAnError) {
  NeckConfig cfg;
  cfg.type = "bifpn";
  try {
    makeNeck(cfg, {16, 32, 64, 128});
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("unknown neck 'bifpn'"), std::string::npos);
  }
}

}  // namespace
}  // namespace riw::riwnet
