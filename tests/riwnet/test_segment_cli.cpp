// `riwslam segment-eval` and `riwslam segment` end to end with a tiny random-weight RiWNet model:
// the JSON layout and the frame / instance counts of a hand-made dataset, the table, KITTI point
// metrics on real kitti-mini frames, masks + overlays per frame, and one-line model errors.
#include <riw/riwnet/model_io.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>

#include "apps/tiny_segmentation_dataset.hpp"
#include "riwnet_test_models.hpp"
#include "test_support.hpp"

namespace riw::riwnet {
namespace {

using ::riw::test::runCli;
using ::riw::test::TempDir;

class SegmentCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // LibTorch's OpenMP workers spin while idle; on a shared 2-core machine that triples the CLI's
    // CPU time (2.6 s -> 0.9 s for a 2-pair run). The CLI children inherit this.
    setenv("OMP_WAIT_POLICY", "passive", 0);
    dir_ = new TempDir;
    torch::manual_seed(5);
    RiWNet net(test::tinyConfig());
    saveModel(*net, model());
    ::riw::test::writeTinySegmentationDataset(data());
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string model() { return dir_->file("tiny.pt"); }
  static std::string data() { return dir_->file("data"); }
  static TempDir* dir_;
};
TempDir* SegmentCli::dir_ = nullptr;

std::vector<std::string> keys(const nlohmann::ordered_json& j) {
  std::vector<std::string> k;
  for (auto it = j.begin(); it != j.end(); ++it) k.push_back(it.key());
  return k;
}

/// Percentages in range, F = 2PR / (P + R).
void expectRatios(const nlohmann::ordered_json& s) {
  const double p = s["precision"], r = s["recall"], f = s["f_measure"], iou = s["iou"];
  for (const double v : {p, r, f, iou}) {
    EXPECT_GE(v, 0.0);
    EXPECT_LE(v, 100.0);
  }
  EXPECT_NEAR(f, p + r > 0 ? 2 * p * r / (p + r) : 0.0, 1e-9);
}

/// Every subset entry: the specified keys first, then the minimum height (default 25 px) with
/// what it ignored, and the same scores over every instance ("all_sizes").
void expectScores(const nlohmann::ordered_json& s, size_t frames, size_t instances, size_t ignored) {
  EXPECT_EQ(keys(s), (std::vector<std::string>{"precision", "recall", "f_measure", "iou", "frames", "instances",
                                               "min_height", "ignored_instances", "ignored_predictions", "all_sizes"}));
  EXPECT_EQ(s["frames"].get<size_t>(), frames);
  EXPECT_EQ(s["instances"].get<size_t>(), instances);
  EXPECT_EQ(s["min_height"].get<int>(), 25);
  EXPECT_EQ(s["ignored_instances"].get<size_t>(), ignored);
  expectRatios(s);
  const auto& all = s["all_sizes"];
  EXPECT_EQ(keys(all), (std::vector<std::string>{"precision", "recall", "f_measure", "iou", "instances"}));
  EXPECT_EQ(all["instances"].get<size_t>(), instances + ignored);
  expectRatios(all);
}

TEST_F(SegmentCli, SegmentEvalJsonHasTheSpecifiedLayoutAndCounts) {
  const auto r = runCli("segment-eval --model " + model() + " --data " + data() + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::ordered_json::parse(r.out);
  EXPECT_EQ(keys(j), (std::vector<std::string>{"model", "subsets"}));
  EXPECT_EQ(j["model"], model());
  EXPECT_EQ(keys(j["subsets"]), (std::vector<std::string>{"clear", "fog", "rain", "illumination", "all"}));
  // Frame 1's cars are 25 and 20 rows high: one counts, one is ignored per variant.
  expectScores(j["subsets"]["clear"], 2, 1, 1);
  expectScores(j["subsets"]["fog"], 2, 1, 1);
  expectScores(j["subsets"]["rain"], 2, 1, 1);
  expectScores(j["subsets"]["illumination"], 4, 2, 2);
  expectScores(j["subsets"]["all"], 10, 5, 5);
  EXPECT_NE(r.err.find("ETA"), std::string::npos) << r.err;  // progress on stderr
  EXPECT_NE(r.err.find("10/10"), std::string::npos) << r.err;  // each distinct pair segmented once
}

TEST_F(SegmentCli, SegmentEvalTableWithChosenSubsetsAndSplit) {
  const auto r = runCli("segment-eval --model " + model() + " --data " + data() + " --subset fog --subset clear --split all");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream out(r.out);
  std::string title, header, fog, clear, extra;
  std::getline(out, title);
  std::getline(out, header);
  std::getline(out, fog);
  std::getline(out, clear);
  EXPECT_FALSE(std::getline(out, extra));
  EXPECT_NE(title.find("split all"), std::string::npos) << title;
  EXPECT_NE(title.find("under 25 px high ignored"), std::string::npos) << title;
  EXPECT_EQ(header, "subset             P (%)     R (%)     F (%)   IoU (%)    frames  instances   ignored  P all (%)  R all (%)  F all (%)");
  for (const auto& [row, name] : {std::pair{fog, "fog"}, std::pair{clear, "clear"}}) {
    std::istringstream cells(row);
    std::string subset;
    double p = -1, r = -1, f = -1, iou = -1, p_all = -1, r_all = -1, f_all = -1;
    size_t frames = 0, instances = 0, ignored = 0;
    ASSERT_TRUE(cells >> subset >> p >> r >> f >> iou >> frames >> instances >> ignored >> p_all >> r_all >> f_all)
        << row;
    EXPECT_EQ(subset, name);
    EXPECT_NEAR(f, p + r > 0 ? 2 * p * r / (p + r) : 0.0, 0.01) << row;
    EXPECT_NEAR(f_all, p_all + r_all > 0 ? 2 * p_all * r_all / (p_all + r_all) : 0.0, 0.01) << row;
    EXPECT_EQ(frames, 3u) << row;  // one train and two test frames with 1 + 2 + 0 cars
    EXPECT_EQ(instances, 1u) << row;  // the 25-row car; the 15- and 20-row ones are ignored
    EXPECT_EQ(ignored, 2u) << row;
  }
}

TEST_F(SegmentCli, SegmentEvalMinimumHeightZeroScoresEveryInstance) {
  const auto r = runCli("segment-eval --model " + model() + " --data " + data() + " --subset all --split all --min-height 0 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto all = nlohmann::ordered_json::parse(r.out)["subsets"]["all"];
  EXPECT_EQ(all["instances"].get<size_t>(), 15u);  // 3 cars x 5 variants
  EXPECT_EQ(all["ignored_instances"].get<size_t>(), 0u);
  for (const char* k : {"precision", "recall", "f_measure", "iou"})
    EXPECT_DOUBLE_EQ(all[k].get<double>(), all["all_sizes"][k].get<double>()) << k;
  EXPECT_EQ(runCli("segment-eval --model " + model() + " --data " + data() + " --min-height -1").exit_code, 2);
}

TEST_F(SegmentCli, SegmentWritesAMaskAndAnOverlayPerFrame) {
  const std::string out = dir_->file("segment_out"), seq = data() + "/sequences/00";
  const auto r = runCli("segment --model " + model() + " --sequence " + seq + " --image-variant image_2_fog --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("segment: 3 frames"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("cut to the scans"), std::string::npos) << r.out;  // no velodyne/: the network's masks
  size_t files = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(out)) files += e.is_regular_file();
  EXPECT_EQ(files, 6u);  // nothing else (no temp files left)
  for (int t = 0; t < 3; ++t) {
    const std::string name = "/00000" + std::to_string(t) + ".png";
    const cv::Mat ids = cv::imread(out + "/moving_masks_2" + name, cv::IMREAD_UNCHANGED);
    const cv::Mat overlay = cv::imread(out + "/overlay" + name, cv::IMREAD_UNCHANGED);
    const cv::Mat image = cv::imread(seq + "/image_2_fog" + name, cv::IMREAD_COLOR);
    ASSERT_EQ(ids.type(), CV_16UC1) << name;
    ASSERT_EQ(overlay.type(), CV_8UC3) << name;
    EXPECT_EQ(ids.size(), image.size());
    EXPECT_EQ(overlay.size(), image.size());
    // Static pixels are the image itself; instance pixels are tinted.
    cv::Mat diff;
    cv::absdiff(overlay, image, diff);
    cv::Mat changed;
    cv::cvtColor(diff, changed, cv::COLOR_BGR2GRAY);
    EXPECT_EQ(cv::countNonZero((changed > 0) & (ids == 0)), 0) << name;
  }
}

TEST_F(SegmentCli, SegmentCutsTheMasksToTheScansUnlessAskedForTheNetworks) {
  RIW_REQUIRE_DATA("kitti-mini/sequences/07");
  const std::string seq = ::riw::test::sharedData("kitti-mini/sequences/07");
  // Category scores near 0.9 everywhere (the prior of the head's bias): masks on every frame.
  RiWNetConfig eager = test::tinyConfig();
  eager.head.prior_prob = 0.9;
  torch::manual_seed(5);
  RiWNet net(eager);
  saveModel(*net, dir_->file("eager.pt"));
  const std::string cut = dir_->file("segment_cut"), raw = dir_->file("segment_raw");
  const auto a = runCli("segment --model " + dir_->file("eager.pt") + " --sequence " + seq + " --out " + cut);
  const auto b = runCli("segment --model " + dir_->file("eager.pt") + " --sequence " + seq + " --network-masks --out " + raw);
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_NE(a.out.find("cut to the scans"), std::string::npos) << a.out;
  EXPECT_EQ(b.out.find("cut to the scans"), std::string::npos) << b.out;
  size_t differing = 0, masked = 0;
  for (int t = 0; t < 10; ++t) {
    const std::string name = "/moving_masks_2/00000" + std::to_string(t) + ".png";
    const cv::Mat x = cv::imread(cut + name, cv::IMREAD_UNCHANGED), y = cv::imread(raw + name, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(x.size(), y.size()) << name;
    differing += cv::countNonZero(x != y) > 0;
    masked += cv::countNonZero(y) > 0;
  }
  EXPECT_EQ(masked, 10u);
  EXPECT_GT(differing, 0u);
}

TEST_F(SegmentCli, KittiPointMetricsOnRealFrames) {
  RIW_REQUIRE_DATA("kitti-mini/sequences/07");
  const auto r = runCli("segment-eval --model " + model() + " --kitti " + ::riw::test::sharedData("kitti-mini/sequences/07") +
                        " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::ordered_json::parse(r.out);
  EXPECT_EQ(keys(j["subsets"]), (std::vector<std::string>{"kitti"}));
  const auto& k = j["subsets"]["kitti"];
  EXPECT_EQ(keys(k), (std::vector<std::string>{"point_precision", "point_recall", "instance_recall",
                                               "false_instances_per_frame", "frames", "instances", "moving_iou",
                                               "moving_true_positives", "moving_false_positives",
                                               "moving_false_negatives"}));
  EXPECT_EQ(k["frames"].get<size_t>(), 10u);
  // 07: 2 moving cars, 20 instance-frames in image_2; those with >= 20 points are scored.
  EXPECT_GT(k["instances"].get<size_t>(), 0u);
  EXPECT_LE(k["instances"].get<size_t>(), 20u);
  for (const char* key : {"point_precision", "point_recall", "instance_recall"}) {
    EXPECT_GE(k[key].get<double>(), 0.0) << key;
    EXPECT_LE(k[key].get<double>(), 100.0) << key;
  }
}

TEST_F(SegmentCli, BadModelFilesAreOneLineErrors) {
  std::ofstream(dir_->file("junk.pt")) << "not a model";
  const auto junk = runCli("segment-eval --model " + dir_->file("junk.pt") + " --data " + data() + " --subset clear");
  EXPECT_EQ(junk.exit_code, 1);
  EXPECT_EQ(junk.err.rfind("error: " + dir_->file("junk.pt") + ": not a RiWNet model file", 0), 0u) << junk.err;
  EXPECT_EQ(std::count(junk.err.begin(), junk.err.end(), '\n'), 1) << junk.err;
  const auto absent = runCli("segment-eval --model " + dir_->file("absent.pt") + " --data " + data());
  EXPECT_EQ(absent.exit_code, 1);
  EXPECT_EQ(absent.err, "error: " + dir_->file("absent.pt") + ": cannot open model file\n");
}

TEST_F(SegmentCli, ModelNotMatchingItsConfigIsAOneLineErrorNamingTheTensor) {
  // A RiWNet file whose config does not fit its tensors (config says twice the backbone width).
  {
    torch::manual_seed(5);
    RiWNet net(test::tinyConfig());
    RiWNetConfig wider = test::tinyConfig();
    wider.backbone.width = 0.5;
    c10::Dict<std::string, torch::Tensor> tensors;
    for (const auto& [name, t] : namedTensors(*net)) tensors.insert(name, t.detach().contiguous());
    c10::impl::GenericDict dict(c10::StringType::get(), c10::AnyType::get());
    dict.insert("format", std::string("riwnet"));
    dict.insert("version", int64_t{1});
    dict.insert("config", wider.toYaml());
    dict.insert("tensors", tensors);
    const std::vector<char> bytes = torch::pickle_save(c10::IValue(dict));
    std::ofstream(dir_->file("mismatch.pt"), std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  const auto mismatch = runCli("segment --model " + dir_->file("mismatch.pt") + " --sequence " + data() +
                               "/sequences/00 --out " + dir_->file("never"));
  EXPECT_EQ(mismatch.exit_code, 1);
  EXPECT_EQ(mismatch.err, "error: " + dir_->file("mismatch.pt") +
                              ": tensor 'backbone.conv1.weight': expected [32, 3, 7, 7], found [16, 3, 7, 7]\n");
  EXPECT_FALSE(std::filesystem::exists(dir_->file("never")));  // nothing written before the model loads
}

}  // namespace
}  // namespace riw::riwnet
