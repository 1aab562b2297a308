// The assembled RiWNet: shapes for every backbone and neck, temporal levels, feature reuse,
// bad input, and that training works (one step lowers the loss; 4 frames are learnt to F >= 0.9).
#include <riw/riwnet/riwnet.hpp>
#include <riw/segmentation/instance_metrics.hpp>

#include <gtest/gtest.h>

#include "riwnet_test_models.hpp"

namespace riw::riwnet {
namespace {

using test::randomImage;
using test::tinyConfig;

void expectHeadShapes(const HeadOutput& h, const RiWNetConfig& c, int64_t batch) {
  ASSERT_EQ(h.category.size(), 5u);
  for (size_t i = 0; i < 5; ++i) {
    const int64_t s = c.head.grids[i];
    EXPECT_EQ(h.category[i].sizes(), (std::vector<int64_t>{batch, c.head.num_classes, s, s}));
    EXPECT_EQ(h.kernels[i].sizes(), (std::vector<int64_t>{batch, c.head.kernel_channels, s, s}));
  }
  EXPECT_EQ(h.mask_features.sizes(),
            (std::vector<int64_t>{batch, c.head.kernel_channels, c.input.paddedHeight() / 4, c.input.paddedWidth() / 4}));
}

TEST(RiWNet, ShapesForEveryBackboneDepthAndNeck) {
  torch::NoGradGuard no_grad;
  for (int depth : {18, 34, 50, 101})
    for (const std::string& neck : neckNames()) {
      if (depth != 18 && neck != "riwfpn") continue;  // necks x depth 18, depths x riwfpn
      RiWNetConfig c = tinyConfig();
      c.backbone.depth = depth;
      c.backbone.width = 0.125;
      c.neck.type = neck;
      c.head.num_classes = 2;
      SCOPED_TRACE("R" + std::to_string(depth) + " " + neck);
      RiWNet net(c);
      net->eval();
      const torch::Tensor a = net->prepare(torch::rand({2, 3, 50, 90})), b = net->prepare(torch::rand({2, 3, 50, 90}));
      EXPECT_EQ(a.sizes(), (std::vector<int64_t>{2, 3, 64, 96}));
      const RiWNetOutput out = net->forward(a, b);
      expectHeadShapes(out.head, c, 2);
      ASSERT_EQ(out.features_t1.size(), 5u);
      EXPECT_EQ(out.features_t1[1].sizes(), (std::vector<int64_t>{2, 32, 8, 12}));
    }
}

TEST(RiWNet, TemporalCellsOnTheConfiguredLevelsOnly) {
  RiWNetConfig c = tinyConfig();
  EXPECT_EQ(RiWNet(c)->temporal->keys(), (std::vector<std::string>{"p3", "p4", "p5"}));
  c.temporal.levels = {2};
  EXPECT_EQ(RiWNet(c)->temporal->keys(), (std::vector<std::string>{"p2"}));
  c.temporal.enabled = false;
  EXPECT_TRUE(RiWNet(c)->temporal->keys().empty());
}

TEST(RiWNet, FrameTPlusOneChangesTheOutputOnlyWhenTemporal) {
  torch::NoGradGuard no_grad;
  for (bool temporal : {true, false}) {
    RiWNetConfig c = tinyConfig();
    c.temporal.enabled = temporal;
    torch::manual_seed(5);
    RiWNet net(c);
    net->eval();
    const torch::Tensor t = net->prepare(randomImage(64, 96, 1));
    const torch::Tensor a = net->forward(t, net->prepare(randomImage(64, 96, 2))).head.mask_features;
    const torch::Tensor b = net->forward(t, net->prepare(randomImage(64, 96, 3))).head.mask_features;
    EXPECT_EQ(torch::equal(a, b), !temporal) << "temporal " << temporal;
  }
}

TEST(RiWNet, ReusedFeaturesOfFrameTPlusOneGiveTheSameResult) {
  torch::NoGradGuard no_grad;
  RiWNetConfig c = tinyConfig();
  c.inference.score_threshold = 0.0;  // random weights: keep every candidate so there is something to compare
  c.inference.update_threshold = 0.0;
  torch::manual_seed(6);
  RiWNet net(c);
  net->eval();
  const torch::Tensor i0 = randomImage(60, 90, 1), i1 = randomImage(60, 90, 2), i2 = randomImage(60, 90, 3);
  FrameFeatures cache;
  net->predict(i0, i1, &cache);
  ASSERT_EQ(cache.size(), 5u);
  const Prediction reused = net->predict(i1, i2, &cache);
  const Prediction fresh = net->predict(i1, i2);
  ASSERT_GT(fresh.scores.size(0), 0);
  ASSERT_EQ(reused.scores.sizes(), fresh.scores.sizes());
  EXPECT_TRUE(torch::allclose(reused.scores, fresh.scores, 1e-4, 1e-6));
  EXPECT_EQ(fresh.masks.sizes(), (std::vector<int64_t>{fresh.scores.size(0), 60, 90}));
  EXPECT_LT((reused.masks != fresh.masks).sum().item<int64_t>(), 10);  // bit-level float noise at the threshold
}

std::string errorOf(RiWNet& net, const torch::Tensor& a, const torch::Tensor& b) {
  try {
    net->predict(a, b);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(RiWNet, BadImagesGiveClearErrors) {
  RiWNet net(tinyConfig());
  net->eval();
  const torch::Tensor ok = torch::rand({1, 3, 40, 60});
  EXPECT_EQ(errorOf(net, torch::Tensor(), ok), "RiWNet: image t is empty");
  EXPECT_EQ(errorOf(net, torch::rand({1, 3, 0, 60}), ok), "RiWNet: image t is empty");
  EXPECT_EQ(errorOf(net, torch::rand({1, 4, 40, 60}), ok), "RiWNet: image t has 4 channels, expected 3 (RGB)");
  EXPECT_EQ(errorOf(net, ok, torch::rand({1, 1, 40, 60})), "RiWNet: image t+1 has 1 channels, expected 3 (RGB)");
  EXPECT_EQ(errorOf(net, ok, torch::rand({1, 3, 40, 61})), "RiWNet: images t and t+1 differ in size (40x60 vs 40x61)");
}

/// A frame pair with moving "cars": textured background, rectangles with a window band that
/// move 3 px to the right in frame t+1. Returns RGB [1,3,64,96] x2 and frame t's masks.
struct Scene {
  torch::Tensor t, t1;
  GroundTruth gt;
  cv::Mat ids;
};

Scene makeScene(uint64_t seed, const std::vector<std::array<int64_t, 4>>& cars) {
  torch::manual_seed(seed);
  Scene s;
  const torch::Tensor background = 0.35 + 0.15 * torch::rand({1, 3, 64, 96});
  s.t = background.clone();
  s.t1 = background.clone();
  s.gt.masks = torch::zeros({static_cast<int64_t>(cars.size()), 64, 96}, torch::kUInt8);
  s.gt.labels = torch::zeros({static_cast<int64_t>(cars.size())}, torch::kInt64);
  s.ids = cv::Mat::zeros(64, 96, CV_16UC1);
  for (size_t k = 0; k < cars.size(); ++k) {
    const auto [y, x, h, w] = cars[k];
    const torch::Tensor paint = torch::tensor({0.85f, 0.15f, 0.1f}).view({1, 3, 1, 1});
    for (auto [img, dx] : {std::pair{s.t, int64_t{0}}, std::pair{s.t1, int64_t{3}}}) {
      img.narrow(2, y, h).narrow(3, x + dx, w).copy_(paint.expand({1, 3, h, w}));
      img.narrow(2, y + 1, h / 3).narrow(3, x + dx + 2, w - 4).fill_(0.05f);  // windows
    }
    s.gt.masks[static_cast<int64_t>(k)].narrow(0, y, h).narrow(1, x, w).fill_(1);
    s.ids(cv::Rect(static_cast<int>(x), static_cast<int>(y), static_cast<int>(w), static_cast<int>(h))).setTo(k + 1);
  }
  return s;
}

std::vector<Scene> fourFrames() {
  return {makeScene(1, {{20, 10, 18, 30}}), makeScene(2, {{30, 50, 22, 36}}),
          makeScene(3, {{10, 8, 16, 24}, {36, 56, 20, 32}}), makeScene(4, {{24, 30, 26, 40}})};
}

torch::Tensor batch(RiWNet& net, const std::vector<Scene>& scenes, bool second) {
  std::vector<torch::Tensor> images;
  for (const Scene& s : scenes) images.push_back(net->prepare(second ? s.t1 : s.t));
  return torch::cat(images, 0);
}

std::vector<GroundTruth> truths(const std::vector<Scene>& scenes) {
  std::vector<GroundTruth> gt;
  for (const Scene& s : scenes) gt.push_back(s.gt);
  return gt;
}

TEST(RiWNet, OneTrainingStepLowersTheLoss) {
  torch::manual_seed(7);
  RiWNet net(tinyConfig());
  net->train();
  const auto scenes = fourFrames();
  const torch::Tensor t = batch(net, scenes, false), t1 = batch(net, scenes, true);
  torch::optim::SGD sgd(net->parameters(), torch::optim::SGDOptions(0.01).momentum(0.9));
  const LossTerms before = net->loss(t, t1, truths(scenes));
  EXPECT_GT(before.num_positive, 0);
  sgd.zero_grad();
  before.total.backward();
  sgd.step();
  torch::NoGradGuard no_grad;
  const LossTerms after = net->loss(t, t1, truths(scenes));
  EXPECT_LT(after.total.item<double>(), before.total.item<double>());
}

TEST(RiWNet, TinyModelOverfitsFourFramesToFMeasureAbove90) {
  torch::manual_seed(8);
  RiWNetConfig c = tinyConfig();
  c.backbone.frozen_bn = false;
  RiWNet net(c);
  net->train();
  const auto scenes = fourFrames();
  const torch::Tensor t = batch(net, scenes, false), t1 = batch(net, scenes, true);
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(2e-3));
  double last = 0;
  for (int step = 0; step < 250; ++step) {
    adam.zero_grad();
    const LossTerms loss = net->loss(t, t1, truths(scenes));
    loss.total.backward();
    adam.step();
    last = loss.total.item<double>();
  }
  net->eval();
  InstanceMetrics metrics;
  for (const Scene& s : scenes) {
    const Prediction p = net->predict(s.t, s.t1);
    metrics.add(toInstanceMasks(p, 0.3).ids, s.ids, 0.5);
  }
  EXPECT_GE(metrics.fMeasure(), 0.9) << "P " << metrics.precision() << " R " << metrics.recall() << " last loss " << last;
  EXPECT_GE(metrics.meanIou(), 0.7);
}

}  // namespace
}  // namespace riw::riwnet

namespace riw::riwnet {
namespace {

/// The inference head skips the kernel branch where no cell is a candidate; on every cell it
/// kept, it must give solo_kernel's exact output, and post-processing must not change.
TEST(RiWNet, CandidateHeadGivesThePostProcessingOfTheFullHead) {
  torch::NoGradGuard no_grad;
  for (double threshold : {0.0, 0.0102, 0.5}) {
    RiWNetConfig c = tinyConfig();
    c.inference.score_threshold = threshold;
    c.inference.update_threshold = 0.0;
    torch::manual_seed(9);
    RiWNet net(c);
    net->eval();
    const auto [ft, ft1] = std::pair{net->features(net->prepare(randomImage(64, 96, 1))), net->features(net->prepare(randomImage(64, 96, 2)))};
    const FrameFeatures fused = net->fuseTemporal(ft, ft1);
    const HeadOutput full = net->head(fused), sparse = net->candidateHead(fused);
    size_t candidates = 0;
    for (size_t l = 0; l < 5; ++l) {
      EXPECT_TRUE(torch::equal(full.category[l], sparse.category[l]));
      const torch::Tensor cells = (full.category[l][0].sigmoid() >= threshold).any(0).flatten().nonzero().flatten();
      candidates += static_cast<size_t>(cells.numel());
      const torch::Tensor a = full.kernels[l][0].flatten(1).index_select(1, cells), b = sparse.kernels[l][0].flatten(1).index_select(1, cells);
      EXPECT_TRUE(torch::allclose(a, b, 1e-4, 1e-5)) << "level " << l;
    }
    const SoloPostprocessor post(c.head, c.inference);
    const Instances x = post.run(full), y = post.run(sparse);
    ASSERT_EQ(x.scores.sizes(), y.scores.sizes()) << "threshold " << threshold;
    EXPECT_TRUE(torch::allclose(x.scores, y.scores, 1e-4, 1e-6));
    const size_t all_cells = 12 * 12 + 10 * 10 + 8 * 8 + 6 * 6 + 4 * 4;
    if (threshold == 0.0) {
      EXPECT_EQ(candidates, all_cells);
    } else if (threshold == 0.5) {
      EXPECT_EQ(candidates, 0u);  // random weights score ~0.01 (the focal prior): nothing
    } else {
      EXPECT_GT(candidates, 0u);  // some cells, not all
      EXPECT_LT(candidates, all_cells);
    }
  }
}

}  // namespace
}  // namespace riw::riwnet

namespace riw::riwnet {
namespace {

/// Training's sparse head: same loss and same gradients as the full head.
TEST(RiWNet, TrainingHeadGivesTheLossAndGradientsOfTheFullHead) {
  torch::manual_seed(12);
  RiWNet net(tinyConfig());
  net->train();
  const auto scenes = fourFrames();
  const torch::Tensor t = batch(net, scenes, false), t1 = batch(net, scenes, true);
  const FrameFeatures p = net->features(t);
  std::vector<std::vector<LevelTargets>> targets;
  for (const Scene& s : scenes) targets.push_back(assignTargets(s.gt, net->config().head, 16, 24));
  auto lossAndGrads = [&](bool sparse) {
    net->zero_grad();
    const HeadOutput h = sparse ? net->trainingHead(p, targets) : net->head(p);
    const LossTerms l = soloLoss(h, targets, net->config().head, 3.0);
    l.total.backward({}, /*retain_graph=*/true);
    std::vector<torch::Tensor> grads;
    for (const auto& prm : net->bbox_head->parameters()) grads.push_back(prm.grad().defined() ? prm.grad().clone() : torch::zeros_like(prm));
    return std::pair{l.total.item<double>(), grads};
  };
  const auto [full_loss, full_grads] = lossAndGrads(false);
  const auto [sparse_loss, sparse_grads] = lossAndGrads(true);
  EXPECT_NEAR(sparse_loss, full_loss, 1e-5 * std::abs(full_loss));
  ASSERT_EQ(full_grads.size(), sparse_grads.size());
  for (size_t i = 0; i < full_grads.size(); ++i)
    EXPECT_TRUE(torch::allclose(sparse_grads[i], full_grads[i], 1e-3, 1e-6)) << "parameter " << i;
}

}  // namespace
}  // namespace riw::riwnet

namespace riw::riwnet {
namespace {

TEST(RiWNet, LossConfigReachesTheFocalLoss) {
  const auto scenes = fourFrames();
  double category[2];
  for (int i = 0; i < 2; ++i) {
    RiWNetConfig c = tinyConfig();
    c.loss.focal_gamma = i == 0 ? 2.0 : 0.0;
    c.loss.focal_alpha = i == 0 ? 0.25 : 0.5;
    torch::manual_seed(13);
    RiWNet net(c);
    net->eval();  // the same BN statistics both times
    torch::NoGradGuard no_grad;
    const LossTerms l = net->loss(batch(net, scenes, false), batch(net, scenes, true), truths(scenes));
    category[i] = l.category.item<double>();
  }
  // Every cell starts near the 0.01 prior, so the positives dominate: their weight
  // alpha (1 - p)^gamma is 0.25 * 0.98 with the defaults and 0.5 with gamma 0, alpha 0.5 (2x).
  EXPECT_GT(category[1], 1.7 * category[0]);
  EXPECT_LT(category[1], 3.0 * category[0]);
}

}  // namespace
}  // namespace riw::riwnet
