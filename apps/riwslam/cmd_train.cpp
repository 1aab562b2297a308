// riwslam train: trains RiWNet on frame pairs of synth-dataset output, Virtual KITTI 2 trees or
// KITTI-layout sequences with moving_masks_2 (riw/datasets/segmentation_dataset.hpp), with the
// schedule and augmentation of the config's `train` section (riw/riwnet/train_config.hpp).
// Checkpoints (atomic) go to --checkpoint (default OUT.ckpt) every train.checkpoint_minutes and
// on SIGINT/SIGTERM (exit 130); --resume continues one bit for bit; the model is written to --out
// when the last step is done.
#include <riw/core/error.hpp>
#include <riw/core/log.hpp>

#include <spdlog/spdlog.h>

#include "commands.hpp"

#ifdef RIW_HAVE_RIWNET
#include <riw/core/interrupt.hpp>
#include <riw/core/progress.hpp>
#include <riw/core/timing.hpp>
#include <riw/datasets/segmentation_dataset.hpp>
#include <riw/riwnet/runtime.hpp>
#include <riw/riwnet/trainer.hpp>

#include <cmath>
#include <cstdio>
#include <memory>
#endif

namespace riw::app {

namespace {

struct TrainArgs {
  std::vector<std::string> data;
  std::string config, out, checkpoint, subset = "all", resume, backbone_weights, init;
  int64_t steps = 0;
  uint64_t seed = 1;
  int threads = 0;
  bool quiet = false;
  bool export_only = false;
  bool balance_subsets = false;
};

#ifdef RIW_HAVE_RIWNET

using riwnet::RiWNetConfig;
using riwnet::TrainConfig;

/// The network sections and the `train` section of one YAML file.
std::pair<RiWNetConfig, TrainConfig> readTrainingConfig(const std::string& path) {
  ConfigReader reader = ConfigReader::fromFile(path);
  TrainConfig train = TrainConfig::fromYaml(reader.section("train"));  // marks its keys read
  RiWNetConfig net;
  try {
    net = RiWNetConfig::fromYaml(reader);  // reads the rest, then rejects unknown keys
  } catch (const Error& e) {
    const std::string msg = e.what();
    if (msg.rfind(path, 0) == 0) throw;
    throwFileError(path, 0, msg);
  }
  return {net, train};
}

SegmentationDataset openData(const TrainArgs& a) {
  SegmentationDataset all;
  for (const std::string& dir : a.data) {
    SegmentationDatasetOptions o;
    o.subset = a.subset;
    o.split = "train";
    all.append(SegmentationDataset::open(dir, o));
  }
  return all;
}

/// Progress line of one step, with exponential moving averages of the losses.
class TrainLog {
 public:
  TrainLog(int64_t first_step, int64_t steps, bool quiet) : first_(first_step), steps_(steps), quiet_(quiet) {}
  void add(const riwnet::StepReport& r, int64_t every) {
    const double k = n_ == 0 ? 1.0 : 0.05;
    total_ += k * (r.total - total_);
    category_ += k * (r.category - category_);
    mask_ += k * (r.mask - mask_);
    ++n_;
    if (quiet_ || (r.step % every != 0 && r.step != steps_)) return;
    const double rate = static_cast<double>(r.step - first_) / std::max(1e-9, watch_.elapsedSeconds());
    const double eta = rate > 0 ? static_cast<double>(steps_ - r.step) / rate : -1;
    std::fprintf(stderr, "train  step %lld/%lld  loss %.4f (category %.4f, mask %.4f, %lld positives)  lr %.2e  |g| %.2f  %.2f steps/s  ETA %s\n",
                 static_cast<long long>(r.step), static_cast<long long>(steps_), total_, category_, mask_,
                 static_cast<long long>(r.positives), r.lr, r.grad_norm, rate, eta >= 0 ? formatDuration(eta).c_str() : "?");
  }

 private:
  int64_t first_, steps_;
  bool quiet_;
  int64_t n_ = 0;
  double total_ = 0, category_ = 0, mask_ = 0;
  Stopwatch watch_;
};

int runTrain(const TrainArgs& a, const CLI::App& cli) {
  if (a.out.empty()) throw Error("train: --out is required");
  const std::string checkpoint = a.checkpoint.empty() ? a.out + ".ckpt" : a.checkpoint;
  SegmentationDataset data = openData(a);
  std::unique_ptr<riwnet::Trainer> trainer;
  if (!a.resume.empty()) {
    trainer = riwnet::Trainer::resume(a.resume, std::move(data));
    // A resumed run keeps its schedule: options that would change it must agree.
    if (!a.config.empty()) {
      auto [net, train] = readTrainingConfig(a.config);
      // --steps overrides the file's steps, on the first run as on this one: the command that
      // started a run with --steps resumes it unchanged.
      if (cli.count("--steps")) train.steps = trainer->trainConfig().steps;
      if (a.balance_subsets) train.balance_subsets = true;
      if (net.toYaml() != trainer->model()->config().toYaml() || train.toYaml() != trainer->trainConfig().toYaml())
        throw Error(a.config + ": differs from the configuration of checkpoint " + a.resume +
                    (train.steps != trainer->trainConfig().steps
                         ? " (steps " + std::to_string(train.steps) + " vs " + std::to_string(trainer->trainConfig().steps) +
                               ": pass --steps)"
                         : ""));
    }
    if (cli.count("--steps") && a.steps != trainer->trainConfig().steps) {
      try {
        trainer->setSteps(a.steps);
      } catch (const Error& e) {
        throw Error(a.resume + ": " + e.what());
      }
    }
    if (cli.count("--seed") && a.seed != trainer->seed()) throw Error(a.resume + ": was started with another --seed");
    if (a.balance_subsets && !trainer->trainConfig().balance_subsets)
      throw Error(a.resume + ": was started without --balance-subsets");
    if (!a.backbone_weights.empty()) throw Error("train: --backbone-weights only starts a run; it cannot join --resume");
    if (!a.init.empty()) throw Error("train: --init only starts a run; it cannot join --resume");
    if (a.export_only) {
      // A look at a run in progress: the weights as they stand, the checkpoint left as it is.
      trainer->saveModel(a.out);
      spdlog::info("train: model of {} at step {}/{} written to {}", a.resume, trainer->step(),
                   trainer->trainConfig().steps, a.out);
      return 0;
    }
    spdlog::info("train: resuming {} at step {}/{}", a.resume, trainer->step(), trainer->trainConfig().steps);
  } else {
    if (a.export_only) throw Error("train: --export-only needs --resume CKPT");
    if (a.config.empty()) throw Error("train: --config is required (or --resume)");
    auto [net, train] = readTrainingConfig(a.config);
    if (cli.count("--steps")) train.steps = a.steps;
    if (a.balance_subsets) train.balance_subsets = true;
    trainer = std::make_unique<riwnet::Trainer>(net, train, std::move(data), a.seed);
    if (!a.init.empty() && !a.backbone_weights.empty()) throw Error("train: --init and --backbone-weights both give initial weights: pass one");
    if (!a.init.empty()) {
      trainer->loadInitialWeights(a.init);
      spdlog::info("train: every weight from {}", a.init);
    }
    if (!a.backbone_weights.empty())
      spdlog::info("train: backbone from {} ({} tensors)", a.backbone_weights, trainer->loadBackboneWeights(a.backbone_weights));
  }
  const TrainConfig& tc = trainer->trainConfig();
  riwnet::configureRuntime(static_cast<int>(cli.count("--threads") ? a.threads : tc.threads));
  spdlog::info("train: {} pairs from {} folder(s), subset {}{}, {} steps of {} pairs, checkpoint {}", trainer->data().size(),
               a.data.size(), a.subset, tc.balance_subsets ? " (weather subsets drawn equally often)" : "", tc.steps, tc.batch,
               checkpoint);
  InterruptGuard interrupt;
  TrainLog progress(trainer->step(), tc.steps, a.quiet);
  const bool finished = trainer->step() >= tc.steps ||
                        trainer->run(checkpoint, [&] { return interrupt.interrupted(); },
                                     [&](const riwnet::StepReport& r) { progress.add(r, tc.log_every); });
  if (!finished) {
    std::fprintf(stderr, "train: interrupted at step %lld; checkpoint %s (continue with --resume %s)\n",
                 static_cast<long long>(trainer->step()), checkpoint.c_str(), checkpoint.c_str());
    return kInterruptedExitCode;
  }
  trainer->saveModel(a.out);
  spdlog::info("train: model written to {}", a.out);
  return 0;
}

#endif

}  // namespace

Command addTrainCommand(CLI::App& root) {
  auto args = std::make_shared<TrainArgs>();
  CLI::App* cli = root.add_subcommand("train", "Train RiWNet on synth-dataset / Virtual KITTI 2 / KITTI-layout frame pairs with moving masks");
  cli->add_option("--data", args->data, "Dataset root (repeatable): synth-dataset output, a VKITTI2 tree or KITTI sequences with moving_masks_2")
      ->required();
  cli->add_option("--config", args->config, "riwnet.yaml: network sections + a 'train' section (schedule, augmentation)");
  cli->add_option("--out", args->out, "Model file written when training ends")->required();
  cli->add_option("--subset", args->subset, "Weather subset to train on")
      ->check(CLI::IsMember({"all", "clear", "fog", "rain", "illumination"}))
      ->capture_default_str();
  cli->add_option("--steps", args->steps, "Optimiser steps (overrides train.steps; with --resume only while the steps taken keep their learning rates)")->check(CLI::PositiveNumber);
  cli->add_option("--resume", args->resume, "Continue this checkpoint (same data; bit-for-bit the same schedule)");
  cli->add_option("--checkpoint", args->checkpoint, "Checkpoint path (default: OUT.ckpt)");
  cli->add_option("--seed", args->seed, "Seed of initial weights, sample order and augmentation")->capture_default_str();
  cli->add_option("--backbone-weights", args->backbone_weights, "torchvision ResNet state dict (Python torch.save) to start the backbone from");
  cli->add_option("--init", args->init, "Model file to start every weight from (fine-tuning with a new schedule; same architecture)");
  cli->add_flag("--balance-subsets", args->balance_subsets,
                "Draw clear, fog, rain and illumination pairs equally often (sets train.balance_subsets)");
  cli->add_option("--threads", args->threads, "LibTorch threads (0 = every core)")->capture_default_str();
  cli->add_flag("--quiet", args->quiet, "No progress lines");
  cli->add_flag("--export-only", args->export_only, "With --resume: write --out from the checkpoint's weights as they stand and stop (the run is not continued)");
  return {cli, [args, cli] {
#ifdef RIW_HAVE_RIWNET
            return runTrain(*args, *cli);
#else
            (void)cli;
            throw Error("train: this riwslam was built without LibTorch (riw::riwnet); install libtorch-dev and rebuild");
            return 1;
#endif
          }};
}

}  // namespace riw::app
