// SOLOv2 target assignment on constructed masks, against hand-computed cells.
// Image 128x128 (mask features 32x32), default grids {40, 36, 24, 16, 12} and scale ranges
// {1,56}, {28,112}, {56,224}, ...; sigma 0.2. Cell of position p on grid S: floor(p * S / 128).
#include <riw/core/error.hpp>
#include <riw/riwnet/targets.hpp>

#include <gtest/gtest.h>

#include <set>

namespace riw::riwnet {
namespace {

constexpr int64_t kSize = 128, kFeature = 32;

torch::Tensor square(int64_t top, int64_t left, int64_t side) {
  torch::Tensor m = torch::zeros({kSize, kSize}, torch::kUInt8);
  m.slice(0, top, top + side).slice(1, left, left + side).fill_(1);
  return m;
}

GroundTruth truth(const std::vector<torch::Tensor>& masks, const std::vector<int64_t>& labels) {
  return {torch::stack(masks), torch::tensor(labels, torch::kInt64)};
}

std::set<int64_t> cells(int64_t grid, int64_t top, int64_t down, int64_t left, int64_t right) {
  std::set<int64_t> s;
  for (int64_t i = top; i <= down; ++i)
    for (int64_t j = left; j <= right; ++j) s.insert(i * grid + j);
  return s;
}

std::set<int64_t> positives(const LevelTargets& t) {
  std::set<int64_t> s;
  for (int64_t k = 0; k < t.positive.numel(); ++k)
    if (t.positive[k].item<bool>()) s.insert(k);
  return s;
}

void expectLevel(const LevelTargets& t, int64_t grid, const std::set<int64_t>& expected, int64_t label, int64_t background) {
  ASSERT_EQ(t.category.sizes(), (std::vector<int64_t>{grid, grid}));
  EXPECT_EQ(positives(t), expected);
  ASSERT_EQ(t.positive_index.numel(), static_cast<int64_t>(expected.size()));
  EXPECT_EQ(t.masks.sizes(), (std::vector<int64_t>{static_cast<int64_t>(expected.size()), kFeature, kFeature}));
  const torch::Tensor flat = t.category.flatten();
  for (int64_t k = 0; k < grid * grid; ++k) EXPECT_EQ(flat[k].item<int64_t>(), expected.count(k) ? label : background) << "cell " << k;
  int64_t previous = -1;
  for (int64_t p = 0; p < t.positive_index.numel(); ++p) {  // ascending cell order
    const int64_t k = t.positive_index[p].item<int64_t>();
    EXPECT_GT(k, previous);
    EXPECT_TRUE(expected.count(k));
    previous = k;
  }
}

TEST(SoloTargets, CentredSquareGoesToTwoOverlappingLevelsWithHandComputedCells) {
  HeadConfig c;
  c.num_classes = 3;
  // Side 40 (rows/cols 44..83): scale 40 lies in [1,56] and [28,112]. Centre of mass 63.5,
  // half region 0.5 * 0.2 * 40 = 4.
  const auto t = assignTargets(truth({square(44, 44, 40)}, {2}), c, kFeature, kFeature);
  ASSERT_EQ(t.size(), 5u);
  // S=40: centre cell floor(63.5*40/128)=19, region floor(59.5*40/128)=18 .. floor(67.5*40/128)=21,
  // limited to 19 +- 1 -> 18..20.
  expectLevel(t[0], 40, cells(40, 18, 20, 18, 20), 2, 3);
  // S=36: centre floor(17.86)=17, region floor(16.73)=16 .. floor(18.98)=18 -> 16..18.
  expectLevel(t[1], 36, cells(36, 16, 18, 16, 18), 2, 3);
  for (size_t l = 2; l < 5; ++l) expectLevel(t[l], c.grids[l], {}, 2, 3);
  // 1/4 target: feature cell r covers pixels 4r+1, 4r+2 -> inside for r = 11..20.
  const torch::Tensor expected = torch::zeros({kFeature, kFeature});
  expected.slice(0, 11, 21).slice(1, 11, 21).fill_(1);
  for (int64_t p = 0; p < t[0].masks.size(0); ++p) EXPECT_TRUE(torch::equal(t[0].masks[p], expected));
  EXPECT_TRUE(torch::equal(t[1].masks[4], expected));
}

TEST(SoloTargets, CornerInstancesAreClippedToTheGrid) {
  HeadConfig c;
  // Bottom-right 5x5 (rows/cols 123..127): scale 5 -> level 0 only. Centre 125: cell
  // floor(39.06)=39, region floor(124.5*40/128)=38 .. min(39, floor(39.2)=39) -> 38..39.
  auto t = assignTargets(truth({square(123, 123, 5)}, {0}), c, kFeature, kFeature);
  expectLevel(t[0], 40, cells(40, 38, 39, 38, 39), 0, 1);
  for (size_t l = 1; l < 5; ++l) expectLevel(t[l], c.grids[l], {}, 0, 1);
  // Top-left 6x6 (rows/cols 0..5): centre 2.5 -> cell 0; region 1.9..3.1 -> cells 0..0.
  t = assignTargets(truth({square(0, 0, 6)}, {0}), c, kFeature, kFeature);
  expectLevel(t[0], 40, {0}, 0, 1);
  // Reference rescale: feature cell 1 samples pixels 5 (in) and 6 (out), mean 0.5 -> kept (>= 0.5);
  // cell (1, 1) has mean 0.25 -> dropped.
  const torch::Tensor m = t[0].masks[0];
  EXPECT_EQ(m[0][0].item<float>(), 1.0f);
  EXPECT_EQ(m[0][1].item<float>(), 1.0f);
  EXPECT_EQ(m[1][0].item<float>(), 1.0f);
  EXPECT_EQ(m[1][1].item<float>(), 0.0f);
  EXPECT_EQ(m.sum().item<float>(), 3.0f);
}

TEST(SoloTargets, EmptyMaskIsSkippedAndInstancesKeepTheirLabels) {
  HeadConfig c;
  c.num_classes = 2;
  // Instance 0 is empty; instance 1 is a 10x10 square at rows 20..29, cols 60..69: scale 10,
  // level 0, centre (24.5, 64.5), half 1 -> rows floor(23.5*0.3125)=7 .. floor(25.5*0.3125)=7,
  // cols floor(63.5*0.3125)=19 .. floor(65.5*0.3125)=20.
  const auto t = assignTargets(truth({torch::zeros({kSize, kSize}, torch::kUInt8), square(20, 60, 10)}, {0, 1}), c, kFeature, kFeature);
  expectLevel(t[0], 40, cells(40, 7, 7, 19, 20), 1, 2);
  for (size_t l = 1; l < 5; ++l) expectLevel(t[l], c.grids[l], {}, 1, 2);
  // Only the empty instance: nothing anywhere.
  const auto none = assignTargets(truth({torch::zeros({kSize, kSize}, torch::kUInt8)}, {0}), c, kFeature, kFeature);
  for (size_t l = 0; l < 5; ++l) expectLevel(none[l], c.grids[l], {}, 0, 2);
}

TEST(SoloTargets, LaterInstanceOwnsSharedCells) {
  HeadConfig c;
  c.num_classes = 2;
  // Two identical squares with different labels: the second owns every cell (category and mask).
  const auto t = assignTargets(truth({square(44, 44, 40), square(44, 44, 40)}, {0, 1}), c, kFeature, kFeature);
  expectLevel(t[0], 40, cells(40, 18, 20, 18, 20), 1, 2);
  EXPECT_EQ(t[0].masks.size(0), 9);
}

TEST(SoloTargets, RejectsBadShapesAndLabels) {
  HeadConfig c;
  EXPECT_THROW(assignTargets(truth({square(0, 0, 6)}, {0}), c, 16, 16), Error);  // masks not 4x features
  EXPECT_THROW(assignTargets(truth({square(0, 0, 6)}, {1}), c, kFeature, kFeature), Error);  // label = background
}

}  // namespace
}  // namespace riw::riwnet
