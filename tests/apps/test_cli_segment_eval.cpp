// `riwslam segment-eval` / `segment` input errors that need no model: each is one line on stderr
// naming the path, and a non-zero exit (1 for bad input, 2 for usage). Runs with or without
// LibTorch: the data is checked before the model loads. Round trips with a model are in
// tests/riwnet/test_segment_cli.cpp.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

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

TEST(SegmentEvalCli, AnyRegisteredSegmenterIsScored) {
  TempDir dir;
  test::writeTinySegmentationDataset(dir.file("data"));
  // The oracle returns the dataset's own masks: every instance found with IoU 1.
  auto r = runCli("segment-eval --segmenter oracle --data " + dir.file("data") + " --split all --subset all --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["model"], "oracle");
  const auto& all = j["subsets"]["all"];
  ASSERT_GT(all["instances"].get<size_t>(), 0u);
  EXPECT_DOUBLE_EQ(all["precision"].get<double>(), 100.0);
  EXPECT_DOUBLE_EQ(all["recall"].get<double>(), 100.0);
  EXPECT_DOUBLE_EQ(all["f_measure"].get<double>(), 100.0);
  EXPECT_DOUBLE_EQ(all["iou"].get<double>(), 100.0);
  // "none" predicts nothing: no instance found.
  r = runCli("segment-eval --segmenter none --data " + dir.file("data") + " --split all --subset all --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  EXPECT_DOUBLE_EQ(j["subsets"]["all"]["recall"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(j["subsets"]["all"]["f_measure"].get<double>(), 0.0);
  // Options reach the segmenter; a bad one is its one-line error.
  r = runCli("segment-eval --segmenter oracle --segmenter-option splat_radius=x --data " + dir.file("data"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("splat_radius must be an integer"), std::string::npos) << r.err;
  r = runCli("segment-eval --segmenter no-such --data " + dir.file("data"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("unknown segmenter 'no-such'"), std::string::npos) << r.err;
}

TEST(SegmentEvalCli, OracleOnRealKittiReachesTheLabelCeiling) {
  const std::string seq = test::sharedData("kitti-mini/sequences/07");
  RIW_REQUIRE_DATA("kitti-mini/sequences/07/labels");
  TempDir dir;
  const auto r = runCli("segment-eval --segmenter oracle --kitti " + seq + " --json --overlay " + dir.file("ov"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto k = nlohmann::json::parse(r.out)["subsets"]["kitti"];
  // An overlay per frame: moving points green, the static ones the splats cover red.
  for (int frame : {0, 9}) {
    const cv::Mat overlay = cv::imread(dir.file("ov/00000" + std::to_string(frame) + ".png"));
    ASSERT_FALSE(overlay.empty()) << frame;
    cv::Mat green, red;
    cv::inRange(overlay, cv::Scalar(0, 255, 0), cv::Scalar(0, 255, 0), green);
    cv::inRange(overlay, cv::Scalar(0, 0, 255), cv::Scalar(0, 0, 255), red);
    EXPECT_GT(cv::countNonZero(green), 50) << frame;
    EXPECT_GT(cv::countNonZero(red), 10) << frame;
  }
  EXPECT_FALSE(std::filesystem::exists(dir.file("ov/000010.png")));
  // Every moving point is inside the oracle's splats, so recall is 1; precision is the share of
  // moving points among the labelled points the 6-pixel discs cover (README: 64 % on 07).
  EXPECT_DOUBLE_EQ(k["point_recall"].get<double>(), 100.0);
  EXPECT_DOUBLE_EQ(k["instance_recall"].get<double>(), 100.0);
  EXPECT_GT(k["point_precision"].get<double>(), 55.0);
  EXPECT_LT(k["point_precision"].get<double>(), 75.0);
  EXPECT_EQ(k["frames"].get<size_t>(), 10u);
}

TEST(SegmentEvalCli, PredictedLabelsGetTheMovingPointIou) {
  const std::string seq = test::sharedData("kitti-mini/sequences/07");
  RIW_REQUIRE_DATA("kitti-mini/sequences/07/labels");
  TempDir dir;
  namespace fs = std::filesystem;
  // The truth itself, in DIR/labels/ (autolabel's layout): IoU 100.
  fs::create_directories(dir.file("same"));
  fs::copy(seq + "/labels", dir.file("same/labels"), fs::copy_options::recursive);
  auto r = runCli("segment-eval --labels " + dir.file("same") + " --kitti " + seq + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto k = nlohmann::json::parse(r.out)["subsets"]["kitti"];
  EXPECT_DOUBLE_EQ(k["moving_iou"].get<double>(), 100.0);
  EXPECT_GT(k["true_positives"].get<size_t>(), 0u);
  EXPECT_EQ(k["false_positives"].get<size_t>(), 0u);
  EXPECT_EQ(k["frames"].get<size_t>(), 10u);
  // All static, in a flat folder: every moving point is a false negative, IoU 0.
  fs::create_directories(dir.file("static"));
  for (const auto& e : fs::directory_iterator(seq + "/labels")) {
    const size_t n = static_cast<size_t>(fs::file_size(e.path())) / 4;
    const std::vector<uint32_t> road(n, 40u);
    std::ofstream(dir.file("static/" + e.path().filename().string()), std::ios::binary)
        .write(reinterpret_cast<const char*>(road.data()), static_cast<std::streamsize>(4 * n));
  }
  r = runCli("segment-eval --labels " + dir.file("static") + " --kitti " + seq + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  k = nlohmann::json::parse(r.out)["subsets"]["kitti"];
  EXPECT_DOUBLE_EQ(k["moving_iou"].get<double>(), 0.0);
  EXPECT_EQ(k["false_negatives"].get<size_t>(), nlohmann::json::parse(runCli("segment-eval --labels " + dir.file("same") +
                                                                             " --kitti " + seq + " --json").out)["subsets"]["kitti"]["true_positives"].get<size_t>());
  // A label file of the wrong length and a missing one: one line naming the file.
  test::writeFile(dir.file("static/000003.label"), "abcd");
  r = runCli("segment-eval --labels " + dir.file("static") + " --kitti " + seq);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(dir.file("static/000003.label") + ": 1 labels for the"), std::string::npos) << r.err;
  fs::remove(dir.file("static/000003.label"));
  r = runCli("segment-eval --labels " + dir.file("static") + " --kitti " + seq);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(dir.file("static/000003.label") + ": missing predicted labels"), std::string::npos) << r.err;
  EXPECT_EQ(runCli("segment-eval --labels " + dir.file("same") + " --data x").exit_code, 2);  // --labels needs --kitti
}

TEST(SegmentEvalCli, UsageErrorsExitTwo) {
  EXPECT_EQ(runCli("segment-eval --model m.pt").exit_code, 2);                     // neither --data nor --kitti
  EXPECT_EQ(runCli("segment-eval --model m.pt --data a --kitti b").exit_code, 2);  // both
  EXPECT_EQ(runCli("segment-eval --data a").exit_code, 2);                         // neither --model nor --segmenter
  EXPECT_EQ(runCli("segment-eval --model m.pt --segmenter oracle --data a").exit_code, 2);  // both
  EXPECT_EQ(runCli("segment-eval --segmenter-option k=v --model m.pt --data a").exit_code, 2);  // option without --segmenter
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
