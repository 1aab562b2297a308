// SegmentationDataset on constructed roots: synth-dataset lists (subsets, splits, pairing of the
// last frame with its predecessor), KITTI-layout sequences with moving_masks_2 (contiguous
// train/test split), and the errors: unknown subset, malformed list line (file:line), missing
// masks, a folder of no known kind.
#include <riw/core/error.hpp>
#include <riw/datasets/segmentation_dataset.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>
#include <set>

#include "apps/tiny_segmentation_dataset.hpp"
#include "test_support.hpp"

namespace riw {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

using test::errorOf;

SegmentationDataset openWith(const std::string& root, const std::string& subset, const std::string& split) {
  SegmentationDatasetOptions o;
  o.subset = subset;
  o.split = split;
  return SegmentationDataset::open(root, o);
}

TEST(PairedFrame, NextFrameOrThePreviousOneAtTheEnd) {
  EXPECT_EQ(pairedFrame(0, 3), 1u);
  EXPECT_EQ(pairedFrame(1, 3), 2u);
  EXPECT_EQ(pairedFrame(2, 3), 1u);
  EXPECT_EQ(pairedFrame(0, 1), 0u);
}

TEST(SegmentationDataset, SynthListsGiveSubsetsSplitsAndPairs) {
  test::TempDir dir;
  test::writeTinySegmentationDataset(dir.path());  // frame 0 train, frames 1-2 test, 5 variants
  EXPECT_EQ(openWith(dir.path(), "all", "train").size(), 5u);
  EXPECT_EQ(openWith(dir.path(), "all", "test").size(), 10u);
  EXPECT_EQ(openWith(dir.path(), "all", "all").size(), 15u);
  EXPECT_EQ(openWith(dir.path(), "illumination", "test").size(), 4u);
  const SegmentationDataset fog = openWith(dir.path(), "fog", "test");
  ASSERT_EQ(fog.size(), 2u);
  EXPECT_EQ(fog.sample(0).variant, "fog");
  EXPECT_THAT(fog.sample(0).image_t, HasSubstr("sequences/00/image_2_fog/000001.png"));
  EXPECT_THAT(fog.sample(0).image_t1, HasSubstr("image_2_fog/000002.png"));
  EXPECT_THAT(fog.sample(1).image_t1, HasSubstr("image_2_fog/000001.png"));  // last frame -> previous
  const SegmentationPair p = fog.load(0);
  EXPECT_EQ(p.mask_t.type(), CV_16UC1);
  EXPECT_EQ(cv::countNonZero(p.mask_t == 2), 30 * 25);  // frame 1's second car
  EXPECT_EQ(p.image_t.size(), cv::Size(96, 64));
}

TEST(SegmentationDataset, KittiLayoutSplitsEachSequenceContiguously) {
  test::TempDir dir;
  const std::string seq = dir.file("sequences/04");
  fs::create_directories(seq + "/image_2");
  fs::create_directories(seq + "/moving_masks_2");
  for (int t = 0; t < 10; ++t) {
    char name[16];
    std::snprintf(name, sizeof name, "%06d.png", t);
    cv::imwrite(seq + "/image_2/" + name, cv::Mat(4, 6, CV_8UC3, cv::Scalar(t, t, t)));
    cv::imwrite(seq + "/moving_masks_2/" + name, cv::Mat(4, 6, CV_16UC1, cv::Scalar(t % 2)));
  }
  SegmentationDatasetOptions o;
  o.test_fraction = 0.3;
  o.split = "train";
  const SegmentationDataset train = SegmentationDataset::open(dir.path(), o);
  o.split = "test";
  const SegmentationDataset test = SegmentationDataset::open(seq, o);  // one sequence dir works too
  ASSERT_EQ(train.size(), 7u);
  ASSERT_EQ(test.size(), 3u);
  EXPECT_EQ(test.sample(0).frame, 7u);
  EXPECT_EQ(train.sample(6).frame, 6u);
  EXPECT_THAT(test.sample(2).image_t1, HasSubstr("000008.png"));
  EXPECT_EQ(cv::countNonZero(test.load(0).mask_t), 24);  // frame 7: every pixel id 1
  // Real images count as clear weather: a fog subset of them is empty.
  o.subset = "fog";
  EXPECT_THAT(errorOf([&] { SegmentationDataset::open(dir.path(), o); }), HasSubstr("no samples for subset 'fog'"));
}

TEST(SegmentationDataset, BadRootsAndListsFailWithOneLine) {
  test::TempDir dir;
  test::writeTinySegmentationDataset(dir.path());
  EXPECT_THAT(errorOf([&] { openWith(dir.path(), "snow", "test"); }), HasSubstr("unknown subset 'snow'"));
  EXPECT_THAT(errorOf([&] { openWith(dir.path(), "all", "val"); }), HasSubstr("unknown split 'val'"));
  std::ofstream(dir.file("subsets/rain_test.txt"), std::ios::app) << "00 1 rain\n";
  EXPECT_THAT(errorOf([&] { openWith(dir.path(), "rain", "test"); }),
              HasSubstr(dir.file("subsets/rain_test.txt") + ":3: expected 'SS NNNNNN variant'"));
  fs::remove(dir.file("sequences/00/moving_masks_2/000001.png"));
  EXPECT_THAT(errorOf([&] { openWith(dir.path(), "fog", "test"); }), HasSubstr("missing"));
  EXPECT_THAT(errorOf([&] { SegmentationDataset::open(dir.file("sequences/00/moving_masks_2")); }),
              HasSubstr("not a segmentation dataset"));
  EXPECT_THAT(errorOf([&] { SegmentationDataset::open(dir.file("nowhere")); }), HasSubstr("no such dataset folder"));
  test::TempDir bare;
  fs::create_directories(bare.file("image_2"));
  EXPECT_THAT(errorOf([&] { SegmentationDataset::open(bare.path()); }), HasSubstr("no moving_masks_2/ folder"));
}

TEST(SegmentationDataset, AppendConcatenatesRoots) {
  test::TempDir a, b;
  test::writeTinySegmentationDataset(a.path());
  test::writeTinySegmentationDataset(b.path());
  SegmentationDataset d = openWith(a.path(), "clear", "all");
  d.append(openWith(b.path(), "clear", "all"));
  ASSERT_EQ(d.size(), 6u);
  std::set<std::string> scenes;
  for (const auto& s : d.samples()) scenes.insert(s.scene);
  EXPECT_EQ(scenes.size(), 2u);  // pairs never cross roots
}

}  // namespace
}  // namespace riw
