// The trainer on a tiny constructed dataset (a KITTI-layout sequence of 96x64 frames with one
// bright moving box): the loss falls, a run split by a checkpoint ends bit for bit where the
// uninterrupted run does, a stop request leaves a checkpoint, and bad checkpoints / other data
// are refused with one line naming the file. Plus the `riwslam train` CLI round trip.
#include <riw/riwnet/model_io.hpp>
#include <riw/riwnet/trainer.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>
#include <fstream>

#include "riwnet/riwnet_test_models.hpp"
#include "test_support.hpp"

namespace riw::riwnet {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

/// sequences/00 with 6 frames: textured grey background, a yellow box (id 1) moving right.
void writeBoxSequence(const std::string& root, int frames = 6) {
  const std::string seq = root + "/sequences/00";
  fs::create_directories(seq + "/image_2");
  fs::create_directories(seq + "/moving_masks_2");
  cv::RNG rng(4);
  for (int t = 0; t < frames; ++t) {
    cv::Mat image(64, 96, CV_8UC3);
    rng.fill(image, cv::RNG::UNIFORM, 60, 120);
    cv::Mat mask = cv::Mat::zeros(64, 96, CV_16UC1);
    const cv::Rect box(10 + 8 * t, 20, 28, 20);
    image(box).setTo(cv::Scalar(0, 220, 240));
    mask(box).setTo(1);
    char name[16];
    std::snprintf(name, sizeof name, "%06d.png", t);
    cv::imwrite(seq + "/image_2/" + name, image);
    cv::imwrite(seq + "/moving_masks_2/" + name, mask);
  }
}

TrainConfig quickTraining(int64_t steps) {
  TrainConfig c;
  c.steps = steps;
  c.lr = 0.01;
  c.warmup_steps = 2;
  c.checkpoint_minutes = 0;
  c.threads = 1;
  return c;
}

SegmentationDataset boxData(const std::string& root) {
  SegmentationDatasetOptions o;
  o.split = "all";
  return SegmentationDataset::open(root, o);
}

TEST(Trainer, LossFallsOnALearnableBox) {
  torch::set_num_threads(1);
  riw::test::TempDir dir;
  writeBoxSequence(dir.path());
  Trainer trainer(test::tinyConfig(), quickTraining(40), boxData(dir.path()), 3);
  double first = 0, last = 0;
  for (int i = 0; i < 40; ++i) {
    const StepReport r = trainer.trainStep();
    ASSERT_TRUE(std::isfinite(r.total));
    EXPECT_GT(r.positives, 0);
    if (i < 5) first += r.total / 5;
    if (i >= 35) last += r.total / 5;
  }
  EXPECT_LT(last, 0.7 * first) << "first " << first << " last " << last;
  EXPECT_EQ(trainer.step(), 40);
  EXPECT_THROW(trainer.trainStep(), Error);  // all steps done
}

TEST(Trainer, ResumedRunEndsBitForBitWhereTheStraightRunEnds) {
  torch::set_num_threads(1);
  riw::test::TempDir dir;
  writeBoxSequence(dir.path());
  Trainer straight(test::tinyConfig(), quickTraining(4), boxData(dir.path()), 9);
  for (int i = 0; i < 4; ++i) straight.trainStep();

  const std::string ckpt = dir.file("run.ckpt");
  {
    Trainer first(test::tinyConfig(), quickTraining(4), boxData(dir.path()), 9);
    int calls = 0;
    // Stop after two steps: run() saves the checkpoint and reports "not finished".
    EXPECT_FALSE(first.run(ckpt, [&] { return calls == 2; }, [&](const StepReport&) { ++calls; }));
    EXPECT_EQ(first.step(), 2);
  }
  auto resumed = Trainer::resume(ckpt, boxData(dir.path()));
  EXPECT_EQ(resumed->step(), 2);
  EXPECT_TRUE(resumed->run(ckpt, nullptr, nullptr));
  EXPECT_EQ(resumed->step(), 4);
  const auto a = namedTensors(*straight.model()), b = namedTensors(*resumed->model());
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(torch::equal(a[i].second, b[i].second)) << a[i].first;
}

TEST(Trainer, ARunShortenedOnResumeEndsWhereAStraightRunOfTheNewLengthEnds) {
  torch::set_num_threads(1);
  riw::test::TempDir dir;
  writeBoxSequence(dir.path());
  // decay_at 0.75 / 0.92: the 4-step schedule decays at step 3, the 12-step one at 9 and 11;
  // steps 0-1 (warm-up) have the same learning rates in both.
  Trainer straight(test::tinyConfig(), quickTraining(4), boxData(dir.path()), 5);
  for (int i = 0; i < 4; ++i) straight.trainStep();
  const std::string ckpt = dir.file("run.ckpt");
  {
    Trainer longer(test::tinyConfig(), quickTraining(12), boxData(dir.path()), 5);
    longer.trainStep();
    longer.trainStep();
    longer.saveCheckpoint(ckpt);
  }
  auto resumed = Trainer::resume(ckpt, boxData(dir.path()));
  EXPECT_THAT(test::errorOf([&] { resumed->setSteps(1); }), HasSubstr("past that already"));
  // A 2-step schedule decays at step 1: step 1 would have had another learning rate.
  EXPECT_THAT(test::errorOf([&] { resumed->setSteps(2); }), HasSubstr("step 1 would have had another learning rate"));
  EXPECT_EQ(resumed->trainConfig().steps, 12);
  resumed->setSteps(4);
  EXPECT_TRUE(resumed->run(ckpt, nullptr, nullptr));
  EXPECT_EQ(resumed->step(), 4);
  const auto a = namedTensors(*straight.model()), b = namedTensors(*resumed->model());
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(torch::equal(a[i].second, b[i].second)) << a[i].first;
  // The checkpoint now records the new length.
  EXPECT_EQ(Trainer::resume(ckpt, boxData(dir.path()))->trainConfig().steps, 4);
}

TEST(Trainer, RefusesOtherDataAndFilesThatAreNoCheckpoint) {
  torch::set_num_threads(1);
  riw::test::TempDir dir;
  writeBoxSequence(dir.file("a"));
  writeBoxSequence(dir.file("b"), 5);
  Trainer t(test::tinyConfig(), quickTraining(1), boxData(dir.file("a")), 1);
  const std::string ckpt = dir.file("a.ckpt");
  t.saveCheckpoint(ckpt);
  EXPECT_THAT(test::errorOf([&] { Trainer::resume(ckpt, boxData(dir.file("b"))); }),
              HasSubstr(ckpt + ": the checkpoint was trained on other data"));
  std::ofstream(dir.file("junk.ckpt")) << "not a checkpoint";
  EXPECT_THAT(test::errorOf([&] { Trainer::resume(dir.file("junk.ckpt"), boxData(dir.file("a"))); }),
              HasSubstr(dir.file("junk.ckpt") + ": not a RiWNet checkpoint"));
  // A model file is not a checkpoint either.
  saveModel(*t.model(), dir.file("model.pt"));
  EXPECT_THAT(test::errorOf([&] { Trainer::resume(dir.file("model.pt"), boxData(dir.file("a"))); }),
              HasSubstr("not a RiWNet checkpoint"));
}

TEST(Trainer, FineTuningStartsFromEveryWeightOfAModelFile) {
  torch::set_num_threads(1);
  riw::test::TempDir dir;
  writeBoxSequence(dir.path());
  Trainer trained(test::tinyConfig(), quickTraining(3), boxData(dir.path()), 1);
  for (int i = 0; i < 3; ++i) trained.trainStep();
  saveModel(*trained.model(), dir.file("trained.pt"));
  // Another seed initialises other weights; --init replaces every one of them.
  Trainer tuned(test::tinyConfig(), quickTraining(2), boxData(dir.path()), 7);
  tuned.loadInitialWeights(dir.file("trained.pt"));
  const auto a = namedTensors(*trained.model()), b = namedTensors(*tuned.model());
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(torch::equal(a[i].second, b[i].second)) << a[i].first;
  // Only before the first step, and only a model of the same architecture.
  tuned.trainStep();
  EXPECT_THAT(test::errorOf([&] { tuned.loadInitialWeights(dir.file("trained.pt")); }),
              HasSubstr(dir.file("trained.pt") + ": initial weights can only start a run"));
  RiWNetConfig wider = test::tinyConfig();
  wider.neck.channels *= 2;
  Trainer other(wider, quickTraining(1), boxData(dir.path()), 1);
  const std::string error = test::errorOf([&] { other.loadInitialWeights(dir.file("trained.pt")); });
  EXPECT_THAT(error, HasSubstr(dir.file("trained.pt") + ": tensor '"));
  EXPECT_EQ(error.find('\n'), std::string::npos);
}

TEST(TrainCli, TrainsResumesAndWritesALoadableModel) {
  riw::test::TempDir dir;
  writeBoxSequence(dir.path());
  std::ofstream(dir.file("tiny.yaml"))
      << "input: {height: 64, width: 96}\n"
         "backbone: {depth: 18, width: 0.25}\n"
         "neck: {type: riwfpn, channels: 32, pti_embed_channels: 8}\n"
         "head: {channels: 64, stacked_convs: 1, kernel_channels: 32, mask_channels: 32, grids: [12, 10, 8, 6, 4]}\n"
         "train: {lr: 0.01, warmup_steps: 1, log_every: 1, threads: 1}\n";
  const std::string out = dir.file("m.pt");
  auto r = riw::test::runCli("train --data " + dir.path() + " --config " + dir.file("tiny.yaml") + " --out " + out + " --steps 2");
  ASSERT_EQ(r.exit_code, 0) << (r.out + r.err);
  EXPECT_THAT((r.out + r.err), HasSubstr("step 2/2"));
  EXPECT_THAT((r.out + r.err), HasSubstr("ETA"));
  EXPECT_EQ(loadModel(out)->config().input.width, 96);
  EXPECT_TRUE(fs::exists(out + ".ckpt"));
  // Resuming a finished run writes the model again; changing its schedule is refused.
  r = riw::test::runCli("train --data " + dir.path() + " --resume " + out + ".ckpt --out " + out + " --steps 3");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT((r.out + r.err), HasSubstr("cannot change the run from 2 to 3 steps at step 2: step 1 would have had another learning rate"));
  // The command that started the run (--config and --steps overriding the file's steps, which
  // the YAML leaves at its default) resumes it; without --steps the file's steps differ.
  r = riw::test::runCli("train --data " + dir.path() + " --config " + dir.file("tiny.yaml") + " --resume " + out +
                        ".ckpt --out " + out + " --steps 2");
  EXPECT_EQ(r.exit_code, 0) << (r.out + r.err);
  r = riw::test::runCli("train --data " + dir.path() + " --config " + dir.file("tiny.yaml") + " --resume " + out +
                        ".ckpt --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT((r.out + r.err), HasSubstr("differs from the configuration of checkpoint " + out + ".ckpt (steps"));
  // --balance-subsets is part of the schedule: it cannot join a run started without it.
  r = riw::test::runCli("train --data " + dir.path() + " --resume " + out + ".ckpt --out " + out + " --balance-subsets");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT((r.out + r.err), HasSubstr(out + ".ckpt: was started without --balance-subsets"));
  r = riw::test::runCli("train --data " + dir.path() + " --config " + dir.file("tiny.yaml") + " --out " + dir.file("b.pt") +
                        " --steps 1 --balance-subsets");
  ASSERT_EQ(r.exit_code, 0) << (r.out + r.err);
  EXPECT_THAT((r.out + r.err), HasSubstr("weather subsets drawn equally often"));
  // --export-only writes the checkpoint's weights without training; it needs --resume.
  r = riw::test::runCli("train --data " + dir.path() + " --resume " + out + ".ckpt --out " + dir.file("e.pt") + " --export-only");
  ASSERT_EQ(r.exit_code, 0) << (r.out + r.err);
  EXPECT_THAT((r.out + r.err), HasSubstr("at step 2/2"));
  const auto exported = namedTensors(*loadModel(dir.file("e.pt"))), trained = namedTensors(*loadModel(out));
  ASSERT_EQ(exported.size(), trained.size());
  for (size_t i = 0; i < exported.size(); ++i) EXPECT_TRUE(torch::equal(exported[i].second, trained[i].second)) << exported[i].first;
  r = riw::test::runCli("train --data " + dir.path() + " --config " + dir.file("tiny.yaml") + " --out " + dir.file("x.pt") + " --export-only");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT((r.out + r.err), HasSubstr("--export-only needs --resume"));
  // --init starts a new run from the model's weights (2 more steps of a new schedule); it
  // cannot join a run or come with --backbone-weights.
  r = riw::test::runCli("train --data " + dir.path() + " --config " + dir.file("tiny.yaml") + " --init " + out + " --out " +
                        dir.file("tuned.pt") + " --steps 2");
  ASSERT_EQ(r.exit_code, 0) << (r.out + r.err);
  EXPECT_THAT((r.out + r.err), HasSubstr("every weight from " + out));
  r = riw::test::runCli("train --data " + dir.path() + " --resume " + out + ".ckpt --init " + out + " --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT((r.out + r.err), HasSubstr("--init only starts a run"));
  r = riw::test::runCli("train --data " + dir.path() + " --config " + dir.file("tiny.yaml") + " --init " + out +
                        " --backbone-weights " + out + " --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT((r.out + r.err), HasSubstr("--init and --backbone-weights"));
  // Unknown keys in the train section name the file and line.
  std::ofstream(dir.file("bad.yaml")) << "train:\n  lr: 0.01\n  momentun: 0.9\n";
  r = riw::test::runCli("train --data " + dir.path() + " --config " + dir.file("bad.yaml") + " --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT((r.out + r.err), HasSubstr(dir.file("bad.yaml") + ":3"));
  EXPECT_THAT((r.out + r.err), HasSubstr("train.momentun"));
  // A folder without masks.
  fs::create_directories(dir.file("empty/image_2"));
  r = riw::test::runCli("train --data " + dir.file("empty") + " --config " + dir.file("tiny.yaml") + " --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT((r.out + r.err), HasSubstr("no moving_masks_2/"));
}

}  // namespace
}  // namespace riw::riwnet
