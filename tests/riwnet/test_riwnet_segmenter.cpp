// The `riwnet` segmenter: registry, options, masks at image resolution, feature reuse, bad input.
#include <riw/riwnet/model_io.hpp>
#include <riw/riwnet/riwnet_segmenter.hpp>
#include <riw/riwnet/torchscript_segmenter.hpp>

#include <gtest/gtest.h>

#include <algorithm>

#include "riwnet_test_models.hpp"
#include "forward_camera.hpp"
#include "test_support.hpp"

namespace riw::riwnet {
namespace {

using test::errorOf;

/// A tiny model whose random weights still produce instances (thresholds lowered).
std::string savedModel(const ::riw::test::TempDir& dir) {
  RiWNetConfig c = test::tinyConfig();
  c.inference.score_threshold = 0.0;
  c.inference.update_threshold = 0.0;
  torch::manual_seed(21);
  RiWNet net(c);
  saveModel(*net, dir.file("tiny.pt"));
  return dir.file("tiny.pt");
}

cv::Mat image(uint64_t seed) {
  cv::Mat m(70, 100, CV_8UC3);
  cv::theRNG().state = seed;
  cv::randu(m, 0, 255);
  return m;
}

TEST(RiWNetSegmenter, RegisteredWithOptionsAndMasksAtImageSize) {
  ::riw::test::TempDir dir;
  SegmenterRegistry registry = SegmenterRegistry::withBuiltins();
  registerSegmenters(registry);
  ASSERT_TRUE(registry.has("riwnet"));
  auto seg = registry.create("riwnet", {{"model", savedModel(dir)}, {"score_threshold", "0"}, {"threads", "1"}});
  EXPECT_EQ(seg->name(), "riwnet");
  const InstanceMasks m = seg->segment(image(1), image(2), {});
  ASSERT_EQ(m.ids.type(), CV_16UC1);
  EXPECT_EQ(m.ids.size(), cv::Size(100, 70));
  EXPECT_FALSE(m.scores.empty());
  for (const auto& [id, score] : m.scores) EXPECT_GT(cv::countNonZero(m.ids == id), 0) << id;
}

TEST(RiWNetSegmenter, ReusesFrameTPlusOneWhenTheNextKeyframeIsThatFrame) {
  ::riw::test::TempDir dir;
  RiWNetSegmenterConfig c;
  c.model = savedModel(dir);
  c.score_threshold = 0.0;
  c.threads = 1;
  RiWNetSegmenter chained(c), fresh(c);
  chained.segment(image(1), image(2), {});
  const InstanceMasks reused = chained.segment(image(2), image(3), {});
  EXPECT_EQ(chained.reusedFeatureCalls(), 1u);
  const InstanceMasks recomputed = fresh.segment(image(2), image(3), {});
  EXPECT_EQ(fresh.reusedFeatureCalls(), 0u);
  ASSERT_EQ(reused.scores.size(), recomputed.scores.size());
  for (const auto& [id, score] : recomputed.scores) EXPECT_NEAR(reused.scores.at(id), score, 1e-4);
  EXPECT_LE(cv::countNonZero(reused.ids != recomputed.ids), 10);
  chained.segment(image(7), image(8), {});  // not adjacent: no reuse
  EXPECT_EQ(chained.reusedFeatureCalls(), 1u);
}

TEST(RiWNetSegmenter, ItsScoreThresholdGivesTheInstancesAboveItOfAnUnthresholdedRun) {
  // The segmenter drops candidates below score_threshold before Matrix NMS and upsampling; the
  // painted instances must be those of a run that keeps every candidate.
  ::riw::test::TempDir dir;
  const std::string model = savedModel(dir);
  RiWNetSegmenter all(riwnetConfigFromOptions({{"model", model}, {"score_threshold", "0"}, {"threads", "1"}}));
  const InstanceMasks every = all.segment(image(5), image(6), {});
  ASSERT_GE(every.scores.size(), 4u);
  std::vector<float> scores;
  for (const auto& [id, score] : every.scores) scores.push_back(score);
  std::sort(scores.rbegin(), scores.rend());
  const double threshold = 0.5 * (scores[2] + scores[3]);  // keeps the best three
  RiWNetSegmenter some(riwnetConfigFromOptions(
      {{"model", model}, {"score_threshold", std::to_string(threshold)}, {"threads", "1"}}));
  const InstanceMasks kept = some.segment(image(5), image(6), {});
  ASSERT_EQ(kept.scores.size(), 3u);
  // Ids go by score, highest first, in both runs; the best three own the same pixels.
  for (const auto& [id, score] : kept.scores) EXPECT_NEAR(score, every.scores.at(id), 1e-5) << id;
  cv::Mat expected = every.ids.clone();
  expected.setTo(0, every.ids > 3);
  EXPECT_EQ(cv::countNonZero(kept.ids != expected), 0);
}

/// The camera of the 100 x 70 test images (f = 50 px).
KittiCalibration forwardCamera() { return ::riw::test::forwardCamera(50, 50, 35); }

/// The road 1.73 m below the sensor (x 2-20 m, y +-12 m) and a box 6-8 m ahead, 4 m wide,
/// 1.5 m high: its front face, and its sides when `sides`.
PointCloud roadAndBox(bool sides) {
  PointCloud scan;
  for (float y = -12.f; y <= 12.f; y += 0.05f)
    for (float x = 2.f; x <= 20.f; x += 0.1f) scan.push({x, y, -1.73f}, 0.f);
  for (float z = -1.73f; z <= -0.23f; z += 0.05f) {
    for (float y = -2.f; y <= 2.f; y += 0.05f) scan.push({6.f, y, z}, 0.f);
    for (float x = 6.05f; sides && x <= 8.f; x += 0.05f) scan.push({x, -2.f, z}, 0.f), scan.push({x, 2.f, z}, 0.f);
  }
  return scan;
}

TEST(RiWNetSegmenter, CutsItsMasksToTheScanWhenTheContextHasOne) {
  ::riw::test::TempDir dir;
  const std::string model = savedModel(dir);
  // The road 1.73 m below and a box front 1.5 m high, 6 m ahead, 4 m wide: the random model's
  // masks fall on both.
  const PointCloud scan = roadAndBox(false);
  const KittiCalibration calib = forwardCamera();
  SegmentationContext ctx;
  ctx.scan = &scan;
  ctx.calib = &calib;

  RiWNetSegmenter refining(riwnetConfigFromOptions({{"model", model}, {"score_threshold", "0"}, {"threads", "1"}}));
  RiWNetSegmenter plain(riwnetConfigFromOptions({{"model", model}, {"score_threshold", "0"}, {"threads", "1"}, {"lidar_refine", "0"}}));
  const InstanceMasks raw = plain.segment(image(1), image(2), ctx);
  const InstanceMasks refined = refining.segment(image(1), image(2), ctx);
  lidar_motion::MaskRefinementCounts counts;
  const InstanceMasks expected = lidar_motion::refineMasksWithScan(raw, scan, calib, {}, &counts);
  EXPECT_EQ(cv::countNonZero(refined.ids != expected.ids), 0);
  EXPECT_EQ(refined.scores, expected.scores);
  EXPECT_EQ(refining.refinementCounts().instances, raw.scores.size());
  EXPECT_EQ(refining.refinementCounts().cut + refining.refinementCounts().dropped, counts.cut + counts.dropped);
  EXPECT_GT(counts.cut + counts.dropped, 0u);
  EXPECT_GT(cv::countNonZero(raw.ids != refined.ids), 0);
  // The static check is off by default: the segmenter asks for no neighbour scans.
  EXPECT_FALSE(refining.needs().neighbour_scans);
  EXPECT_EQ(refining.staticCheckCounts().judged, 0u);
  // Without a scan in the context, the network's masks as they are.
  const InstanceMasks no_scan = refining.segment(image(3), image(4), {});
  const InstanceMasks no_scan_plain = plain.segment(image(3), image(4), {});
  EXPECT_EQ(cv::countNonZero(no_scan.ids != no_scan_plain.ids), 0);
}

TEST(RiWNetSegmenter, WithStaticCheckItDropsTheMasksOfObjectsThatStandStill) {
  ::riw::test::TempDir dir;
  const std::string model = savedModel(dir);
  // The road and a box 6-8 m ahead, its front and both sides scanned; the neighbour scans are
  // the same scan (the ego car waits, the box stands still).
  const PointCloud scan = roadAndBox(true);
  const KittiCalibration calib = forwardCamera();
  SegmentationContext ctx;
  ctx.scan = &scan;
  ctx.calib = &calib;
  ctx.previous_scan = ctx.next_scan = &scan;
  ctx.T_t_tm1 = ctx.T_t_t1 = SE3();

  const SegmenterOptions base = {{"model", model}, {"score_threshold", "0"}, {"threads", "1"}};
  SegmenterOptions with_check = base;
  with_check["static_check"] = "1";
  RiWNetSegmenter checking(riwnetConfigFromOptions(with_check)), cutting(riwnetConfigFromOptions(base));
  EXPECT_TRUE(checking.needs().neighbour_scans);
  const InstanceMasks cut = cutting.segment(image(1), image(2), ctx);
  const InstanceMasks checked = checking.segment(image(1), image(2), ctx);
  const lidar_motion::StaticCheckCounts& counts = checking.staticCheckCounts();
  ASSERT_GT(counts.judged, 0u);
  EXPECT_EQ(counts.dropped, counts.judged);  // every mask cut to the box
  EXPECT_EQ(checked.scores.size() + counts.dropped, cut.scores.size());
  for (const auto& [id, score] : checked.scores) {
    ASSERT_EQ(cut.scores.count(id), 1u);
    EXPECT_EQ(cv::countNonZero(checked.ids == id), cv::countNonZero(cut.ids == id));
  }
}

TEST(RiWNetSegmenter, BadOptionsAndModelsGiveClearErrors) {
  ::riw::test::TempDir dir;
  EXPECT_EQ(errorOf([] { riwnetConfigFromOptions({{"modle", "x.pt"}}); }),
            "riwnet segmenter: unknown option 'modle' (known: lidar_refine, mask_threshold, model, score_threshold, "
            "static_check, threads)");
  EXPECT_EQ(errorOf([] { riwnetConfigFromOptions({{"lidar_refine", "2"}}); }), "riwnet segmenter: lidar_refine must be 0 or 1");
  EXPECT_EQ(errorOf([] { riwnetConfigFromOptions({{"static_check", "yes"}}); }),
            "segmenter option 'static_check': not a number: 'yes'");
  EXPECT_EQ(errorOf([] { riwnetConfigFromOptions({{"static_check", "3"}}); }), "riwnet segmenter: static_check must be 0 or 1");
  EXPECT_EQ(errorOf([] { riwnetConfigFromOptions({{"score_threshold", "high"}}); }),
            "segmenter option 'score_threshold': not a number: 'high'");
  EXPECT_EQ(errorOf([] { riwnetConfigFromOptions({{"mask_threshold", "1.5"}}); }), "riwnet segmenter: mask_threshold must be in (0, 1)");
  RiWNetSegmenterConfig c;
  c.model = dir.file("absent.pt");
  EXPECT_EQ(errorOf([&] { RiWNetSegmenter s(c); }), dir.file("absent.pt") + ": cannot open model file");
  RiWNetSegmenter ok([&] {
    RiWNetSegmenterConfig good;
    good.model = savedModel(dir);
    return good;
  }());
  EXPECT_EQ(errorOf([&] { ok.segment(cv::Mat(), cv::Mat(), {}); }), "riwnet segmenter: empty image");
  EXPECT_EQ(errorOf([&] { ok.segment(image(1), cv::Mat::zeros(10, 10, CV_8UC3), {}); }),
            "riwnet segmenter: images t and t+1 differ in size");
}

}  // namespace
}  // namespace riw::riwnet
