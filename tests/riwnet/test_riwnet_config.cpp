// RiWNet's YAML config: defaults, the scale ranges scaled to the input, round trip, errors with file:line.
#include <riw/riwnet/config.hpp>

#include <gtest/gtest.h>

#include "test_support.hpp"

namespace riw::riwnet {
namespace {

std::string errorOf(const std::string& yaml) {
  try {
    RiWNetConfig::fromString(yaml, "net.yaml");
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(RiWNetConfig, DefaultsAreTheCpuModel) {
  const RiWNetConfig c;
  EXPECT_EQ(c.backbone.depth, 18);
  EXPECT_DOUBLE_EQ(c.backbone.width, 0.5);
  EXPECT_EQ(c.neck.type, "riwfpn");
  EXPECT_EQ(c.neck.channels, 64);
  EXPECT_EQ(c.temporal.levels, (std::vector<int>{3, 4, 5}));
  EXPECT_EQ(c.head.stacked_convs, 2);
  EXPECT_EQ(c.head.channels, 256);
  EXPECT_EQ(c.head.kernel_channels, 128);
  EXPECT_EQ(c.head.grids, (std::vector<int64_t>{40, 36, 24, 16, 12}));
  EXPECT_EQ(c.input.paddedHeight(), 192);
  EXPECT_EQ(c.input.paddedWidth(), 640);
  // The light-448 ranges (1,56) ... (224,896) times 188/448.
  ASSERT_EQ(c.head.scale_ranges.size(), 5u);
  EXPECT_DOUBLE_EQ(c.head.scale_ranges[0].second, 56.0 * 188 / 448);
  EXPECT_DOUBLE_EQ(c.head.scale_ranges[4].first, 94.0);
  EXPECT_DOUBLE_EQ(c.head.scale_ranges[4].second, 376.0);
}

TEST(RiWNetConfig, YamlRoundTripKeepsEveryValue) {
  RiWNetConfig c = RiWNetConfig::fromString(
      "backbone: {depth: 50, width: 0.75, frozen_bn: true}\n"
      "neck: {type: pafpn, channels: 96}\n"
      "temporal: {levels: [2]}\n"
      "head: {size: full, num_classes: 3, grids: [20, 18, 12, 8, 6]}\n"
      "input: {height: 256, width: 832}\n"
      "inference: {score_threshold: 0.2}\n",
      "net.yaml");
  EXPECT_EQ(c.head.stacked_convs, 4);  // the full preset
  EXPECT_EQ(c.head.in_channels, 96);
  EXPECT_DOUBLE_EQ(c.head.scale_ranges[0].second, 56.0 * 256 / 448);
  const RiWNetConfig back = RiWNetConfig::fromString(c.toYaml(), "back.yaml");
  EXPECT_EQ(back.toYaml(), c.toYaml());
  EXPECT_EQ(back.backbone.depth, 50);
  EXPECT_DOUBLE_EQ(back.backbone.width, 0.75);
  EXPECT_TRUE(back.backbone.frozen_bn);
  EXPECT_EQ(back.neck.type, "pafpn");
  EXPECT_EQ(back.temporal.levels, (std::vector<int>{2}));
  EXPECT_EQ(back.head.num_classes, 3);
  EXPECT_EQ(back.head.grids, (std::vector<int64_t>{20, 18, 12, 8, 6}));
  EXPECT_EQ(back.head.scale_ranges, c.head.scale_ranges);
  EXPECT_DOUBLE_EQ(back.inference.score_threshold, 0.2);
}

TEST(RiWNetConfig, ExplicitScaleRangesWin) {
  const RiWNetConfig c = RiWNetConfig::fromString("head: {scale_ranges: [[1, 10], [5, 20], [10, 40], [20, 80], [40, 1000]]}\n", "x");
  EXPECT_DOUBLE_EQ(c.head.scale_ranges[4].second, 1000.0);
}

TEST(RiWNetConfig, BadKeysAndValuesNameFileAndLine) {
  EXPECT_EQ(errorOf("neck:\n  type: riwfpn\n  chanels: 64\n"), "net.yaml:3: unknown key 'neck.chanels'");
  EXPECT_EQ(errorOf("backbone: {depth: 18}\nneck:\n  type: bifpn\n"),
            "net.yaml:3: 'neck.type' = 'bifpn' is not one of: fpn, pafpn, hrfpn, riwfpn");
  EXPECT_EQ(errorOf("backbone:\n  depth: 20\n"), "net.yaml:2: 'backbone.depth' = 20 is not one of: 18, 34, 50, 101");
  EXPECT_EQ(errorOf("head:\n  size: huge\n"), "net.yaml:2: 'head.size' = 'huge' is not one of: light, full");
  EXPECT_EQ(errorOf("temporal:\n  levels: [3, 9]\n"), "net.yaml:2: 'temporal.levels' holds 9: levels are 2..6");
  EXPECT_NE(errorOf("head: {grids: [40, 36]}\n").find("net.yaml: head.grids must have 5 entries"), std::string::npos);
  EXPECT_NE(errorOf("head: {scale_ranges: [[3]]}\n").find("net.yaml:1: 'head.scale_ranges' must be pairs"), std::string::npos);
}

TEST(RiWNetConfig, MissingFileIsNamed) {
  test::TempDir dir;
  try {
    RiWNetConfig::fromFile(dir.file("absent.yaml"));
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("absent.yaml"), std::string::npos);
  }
}

}  // namespace
}  // namespace riw::riwnet
