// `riwslam segment-eval` / `segment` input errors that need no model: each is one line on stderr
// naming the path, and a non-zero exit (1 for bad input, 2 for usage). Runs with or without
// LibTorch: the data is checked before the model loads. Round trips with a model are in
// tests/riwnet/test_segment_cli.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "apps/tiny_segmentation_dataset.hpp"
#include "test_support.hpp"

namespace riw {
namespace {

using test::runCli;
using test::TempDir;

size_t lines(const std::string& s) { return static_cast<size_t>(std::count(s.begin(), s.end(), '\n')); }

TEST(SegmentEvalCli, UnknownSubsetIsOneLineNamingTheDataset) {
  TempDir dir;
  test::writeTinySegmentationDataset(dir.file("data"));
  const auto r = runCli("segment-eval --model absent.pt --data " + dir.file("data") + " --subset snow");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, "error: " + dir.file("data") +
                       ": unknown subset 'snow' (known: all, clear, fog, rain, illumination)\n");
  EXPECT_EQ(r.out, "");
}

TEST(SegmentEvalCli, DatasetWithoutMasksIsOneLineNamingTheMissingMask) {
  TempDir dir;
  test::writeTinySegmentationDataset(dir.file("data"), false);
  const auto r = runCli("segment-eval --model absent.pt --data " + dir.file("data") + " --subset fog");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(lines(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find("fog_test.txt:1: missing " + dir.file("data") + "/sequences/00/moving_masks_2/000001.png"),
            std::string::npos)
      << r.err;
}

TEST(SegmentEvalCli, KittiLayoutWithoutMasksIsOneLineNamingTheSequence) {
  TempDir dir;
  test::writeTinySegmentationDataset(dir.file("data"), false);
  const auto k = runCli("segment-eval --model absent.pt --data " + dir.file("data") + "/sequences/00 --subset clear");
  EXPECT_EQ(k.exit_code, 1);
  EXPECT_EQ(k.err, "error: " + dir.file("data") +
                       "/sequences/00: no moving_masks_2/ folder (nothing to train or score on)\n");
}

TEST(SegmentEvalCli, KittiSequenceWithoutLabelsIsOneLineNamingTheLabels) {
  TempDir dir;
  test::writeTinySegmentationDataset(dir.file("data"));
  const std::string seq = dir.file("data") + "/sequences/00";
  const auto r = runCli("segment-eval --model absent.pt --kitti " + seq);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, "error: " + seq + "/labels: no SemanticKITTI labels (--kitti needs labels/NNNNNN.label)\n");
}

TEST(SegmentEvalCli, UsageErrorsExitTwo) {
  EXPECT_EQ(runCli("segment-eval --model m.pt").exit_code, 2);                     // neither --data nor --kitti
  EXPECT_EQ(runCli("segment-eval --model m.pt --data a --kitti b").exit_code, 2);  // both
}

TEST(SegmentInputCli, MissingImageVariantIsOneLineNamingTheFolder) {
  TempDir dir;
  test::writeTinySegmentationDataset(dir.file("data"));
  const std::string seq = dir.file("data") + "/sequences/00";
  const auto r = runCli("segment --model absent.pt --sequence " + seq + " --image-variant image_2_snow --out " +
                        dir.file("out"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, "error: " + seq + "/image_2_snow: no images (expected image_2_snow/000000.png)\n");
  EXPECT_FALSE(std::filesystem::exists(dir.file("out")));
}

}  // namespace
}  // namespace riw
