#pragma once
// RiWNet training: frame pairs from a SegmentationDataset, augmented (augment.hpp), SGD with
// momentum (sgd.hpp) on the SOLOv2 losses, the lr schedule of train_config.hpp, checkpoints.
//
// Everything random is a pure function of (seed, step): the samples of step k come from the
// permutation of epoch floor(k * batch / N) and the augmentation of slot j from an RNG seeded by
// (seed, k, j); the weights start from torch::manual_seed(seed). So a run resumed from a
// checkpoint (weights, BN statistics, momentum buffers, step) continues bit for bit as the
// uninterrupted run would (same thread count, same data).
#include <riw/datasets/segmentation_dataset.hpp>
#include <riw/riwnet/augment.hpp>
#include <riw/riwnet/riwnet.hpp>
#include <riw/riwnet/sgd.hpp>
#include <riw/riwnet/train_config.hpp>

#include <cstdint>
#include <functional>
#include <future>
#include <memory>
#include <string>
#include <vector>

namespace riw::riwnet {

/// Losses of one step (batch means), the learning rate it used and the gradient norm.
struct StepReport {
  int64_t step = 0;  // steps done after this one
  double total = 0, category = 0, mask = 0;
  int64_t positives = 0;
  double lr = 0, grad_norm = 0;
};

/// Dataset indices of step `step`'s batch: consecutive slices of per-epoch permutations.
std::vector<size_t> batchIndices(size_t dataset_size, int64_t batch, int64_t step, uint64_t seed);

/// The sample indices an epoch draws from: every sample once, or with `balance_subsets` each
/// sample repeated round(largest subset / its subset) times, so that every weather subset
/// present (subsetOfVariant) is drawn about equally often.
std::vector<size_t> samplingPool(const SegmentationDataset& data, bool balance_subsets);

/// Identity of a dataset's sample list (count + hash of the paths), stored in checkpoints.
std::string datasetFingerprint(const SegmentationDataset& data);

class Trainer {
 public:
  /// A fresh run: the network of `net` initialised from `seed`.
  Trainer(const RiWNetConfig& net, const TrainConfig& train, SegmentationDataset data, uint64_t seed);
  /// Continues a checkpoint; the data must be the dataset it was trained on (fingerprint).
  static std::unique_ptr<Trainer> resume(const std::string& checkpoint, SegmentationDataset data);

  /// Starts the backbone from a torchvision ResNet state dict (Python torch.save); returns the
  /// number of tensors loaded. Only before the first step.
  size_t loadBackboneWeights(const std::string& path);
  /// Starts the whole network from a model file (fine-tuning: a new schedule on new or more
  /// data from trained weights). The file's architecture must be this run's; the first
  /// mismatching tensor fails with one line naming the file. Only before the first step.
  void loadInitialWeights(const std::string& model_path);

  /// One optimiser step on the next batch.
  StepReport trainStep();
  /// Steps until config.steps or until stop() says so; calls report after every step and saves
  /// a checkpoint every checkpoint_minutes and when it stops early. Returns true when finished.
  bool run(const std::string& checkpoint_path, const std::function<bool()>& stop,
           const std::function<void(const StepReport&)>& report);

  /// Writes weights, momentum, step and configs atomically.
  void saveCheckpoint(const std::string& path) const;
  /// The trained network (inference thresholds as configured) written as a model file.
  void saveModel(const std::string& path);

  /// Lengthens or shortens the run to `steps` (>= step()). Allowed only while every step taken so
  /// far had the same learning rate under both schedules (before the first decay of either), so
  /// the run stays bit for bit the one a fresh start with `steps` would give; throws otherwise.
  void setSteps(int64_t steps);

  int64_t step() const { return step_; }
  uint64_t seed() const { return seed_; }
  const TrainConfig& trainConfig() const { return train_; }
  RiWNet& model() { return model_; }
  const SegmentationDataset& data() const { return data_; }

 private:
  std::vector<TrainingExample> loadBatch(int64_t step) const;

  TrainConfig train_;
  SegmentationDataset data_;
  std::vector<size_t> pool_;  // samplingPool(data_, train_.balance_subsets)
  uint64_t seed_;
  RiWNet model_{nullptr};
  std::unique_ptr<MomentumSgd> sgd_;
  int64_t step_ = 0;
  // The next batch, read and augmented on another thread while this one trains.
  std::future<std::vector<TrainingExample>> prefetch_;
  int64_t prefetch_step_ = -1;
};

}  // namespace riw::riwnet
