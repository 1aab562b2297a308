// The torchscript segmenter loads a module saved here (compiled from TorchScript source in C++,
// exactly what torch.jit.script(...).save() produces in Python) and follows the documented contract.
#include <riw/core/error.hpp>
#include <riw/riwnet/torchscript_segmenter.hpp>

#include <gtest/gtest.h>
#include <torch/script.h>

#include "test_support.hpp"

namespace riw::riwnet {
namespace {

// Instance k is "colour channel k above 0.5", at half resolution (exercises the resize back),
// with fixed scores 0.9 (red), 0.2 (green), 0.6 (blue).
const char* kModelSource = R"JIT(
def forward(self, a, b):
    half = a[0, :, ::2, ::2]
    masks = (half > 0.5).float()
    masks = torch.stack([masks[0], masks[1], masks[2]])
    scores = torch.tensor([0.9, 0.2, 0.6])
    return masks, scores
)JIT";

std::string saveModel(const test::TempDir& dir) {
  torch::jit::Module m("RiwTestSegmenter");
  m.define(kModelSource);
  const std::string path = dir.file("model.pt");
  m.save(path);
  return path;
}

TEST(TorchScriptSegmenter, FollowsContractWithScoreOrderAndThreshold) {
  test::TempDir dir;
  const std::string model = saveModel(dir);
  SegmenterRegistry registry = SegmenterRegistry::withBuiltins();
  registerSegmenters(registry);
  auto seg = registry.create("torchscript", {{"model", model}, {"score_threshold", "0.3"}});
  // BGR image 80x40: red block x in [0,40), blue block x in [20,60) y in [0,20) (overlaps red).
  cv::Mat img(40, 80, CV_8UC3, cv::Scalar(0, 0, 0));
  img(cv::Rect(0, 0, 40, 40)).setTo(cv::Scalar(0, 0, 255));
  img(cv::Rect(20, 0, 40, 20)) += cv::Scalar(255, 0, 0);
  img(cv::Rect(60, 20, 20, 20)).setTo(cv::Scalar(0, 255, 0));  // green: score 0.2 -> dropped
  const InstanceMasks out = seg->segment(img, img, {});
  ASSERT_EQ(out.ids.type(), CV_16UC1);
  ASSERT_EQ(out.ids.size(), img.size());
  ASSERT_EQ(out.scores.size(), 2u);
  EXPECT_FLOAT_EQ(out.scores.at(1), 0.9f);  // ids in descending score order
  EXPECT_FLOAT_EQ(out.scores.at(2), 0.6f);
  EXPECT_EQ(out.ids.at<uint16_t>(30, 10), 1);  // red only
  EXPECT_EQ(out.ids.at<uint16_t>(10, 30), 1);  // red and blue overlap: higher score wins
  EXPECT_EQ(out.ids.at<uint16_t>(10, 50), 2);  // blue only
  EXPECT_EQ(out.ids.at<uint16_t>(30, 70), 0);  // green below the score threshold
  EXPECT_EQ(out.ids.at<uint16_t>(30, 50), 0);  // background
}

TEST(TorchScriptSegmenter, MissingAndInvalidModelFilesNameTheFile) {
  test::TempDir dir;
  TorchScriptSegmenterConfig c;
  c.model_path = dir.file("absent.pt");
  try {
    TorchScriptSegmenter s(c);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("absent.pt"), std::string::npos);
  }
  c.model_path = dir.file("garbage.pt");
  test::writeFile(c.model_path, "this is not a zip archive");
  try {
    TorchScriptSegmenter s(c);
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("garbage.pt"), std::string::npos);
    EXPECT_EQ(msg.find('\n'), std::string::npos);
  }
  EXPECT_THROW(torchScriptConfigFromOptions({}), Error);
}

}  // namespace
}  // namespace riw::riwnet
