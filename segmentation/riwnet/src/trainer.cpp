#include <riw/core/error.hpp>
#include <riw/core/timing.hpp>
#include <riw/riwnet/model_io.hpp>
#include <riw/riwnet/state_dict.hpp>
#include <riw/riwnet/trainer.hpp>

#include <algorithm>
#include <map>
#include <numeric>

#include "checkpoint.hpp"

namespace riw::riwnet {

namespace {

/// SplitMix64: decorrelated 64-bit seeds from (seed, a, b).
uint64_t mixSeed(uint64_t seed, uint64_t a, uint64_t b = 0) {
  uint64_t z = seed ^ (a * 0x9E3779B97F4A7C15ull) ^ (b * 0xC2B2AE3D27D4EB4Full);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

RiWNet freshModel(const RiWNetConfig& net, uint64_t seed) {
  torch::manual_seed(seed);
  RiWNet model(net);
  model->train();
  return model;
}

}  // namespace

std::vector<size_t> batchIndices(size_t n, int64_t batch, int64_t step, uint64_t seed) {
  if (n == 0) throw Error("training: the dataset is empty");
  std::vector<size_t> out;
  uint64_t epoch = UINT64_MAX;
  std::vector<size_t> order;
  for (int64_t j = 0; j < batch; ++j) {
    const uint64_t k = static_cast<uint64_t>(step) * static_cast<uint64_t>(batch) + static_cast<uint64_t>(j);
    if (k / n != epoch) {
      epoch = k / n;
      order.resize(n);
      std::iota(order.begin(), order.end(), size_t{0});
      std::mt19937_64 rng(mixSeed(seed, 0x51ull, epoch));
      std::shuffle(order.begin(), order.end(), rng);
    }
    out.push_back(order[k % n]);
  }
  return out;
}

std::vector<size_t> samplingPool(const SegmentationDataset& data, bool balance_subsets) {
  std::vector<size_t> pool(data.size());
  std::iota(pool.begin(), pool.end(), size_t{0});
  if (!balance_subsets) return pool;
  std::map<std::string, size_t> count;
  for (const auto& s : data.samples()) ++count[subsetOfVariant(s.variant)];
  size_t largest = 0;
  for (const auto& [subset, n] : count) largest = std::max(largest, n);
  pool.clear();
  for (size_t i = 0; i < data.size(); ++i) {
    const size_t n = count[subsetOfVariant(data.sample(i).variant)];
    const size_t repeats = std::max<size_t>(1, (largest + n / 2) / n);
    pool.insert(pool.end(), repeats, i);
  }
  return pool;
}

std::string datasetFingerprint(const SegmentationDataset& data) {
  uint64_t h = 1469598103934665603ull;  // FNV-1a over every path and variant
  const auto feed = [&h](const std::string& s) {
    for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
    h = (h ^ 0xFF) * 1099511628211ull;
  };
  for (const auto& s : data.samples()) {
    feed(s.image_t);
    feed(s.image_t1);
    feed(s.mask_t);
    feed(s.vkitti_variation + "#" + std::to_string(s.vkitti_frame));
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "%zu samples, %016llx", data.size(), static_cast<unsigned long long>(h));
  return buf;
}

Trainer::Trainer(const RiWNetConfig& net, const TrainConfig& train, SegmentationDataset data, uint64_t seed)
    : train_(train), data_(std::move(data)), seed_(seed), model_(freshModel(net, seed)) {
  train_.validate();
  if (data_.empty()) throw Error("training: the dataset is empty");
  pool_ = samplingPool(data_, train_.balance_subsets);
  sgd_ = std::make_unique<MomentumSgd>(trainableParameters(*model_), train_.momentum, train_.weight_decay);
}

std::unique_ptr<Trainer> Trainer::resume(const std::string& path, SegmentationDataset data) {
  const CheckpointContents c = readCheckpoint(path);
  auto trainer = std::make_unique<Trainer>(c.net, c.train, std::move(data), c.seed);
  const std::string fingerprint = datasetFingerprint(trainer->data_);
  if (fingerprint != c.data_fingerprint)
    throwFileError(path, 0, "the checkpoint was trained on other data (" + c.data_fingerprint + ", given " + fingerprint +
                                "): pass the same --data, --subset and dataset contents");
  assignTensors(*trainer->model_, c.tensors, path);
  try {
    trainer->sgd_->setMomentumBuffers(c.momentum);
  } catch (const Error& e) {
    throwFileError(path, 0, e.what());
  }
  trainer->step_ = c.step;
  return trainer;
}

size_t Trainer::loadBackboneWeights(const std::string& path) {
  if (step_ != 0) throw Error(path + ": backbone weights can only start a run, not join one at step " + std::to_string(step_));
  const LoadReport r = loadStateDict(*model_->backbone, readStateDict(path), path);
  if (r.loaded.empty()) throwFileError(path, 0, "no tensor of this file fits the backbone (is it a torchvision ResNet?)");
  return r.loaded.size();
}

void Trainer::loadInitialWeights(const std::string& model_path) {
  if (step_ != 0) throw Error(model_path + ": initial weights can only start a run, not join one at step " + std::to_string(step_));
  loadWeights(*model_, model_path);
}

std::vector<TrainingExample> Trainer::loadBatch(int64_t step) const {
  const RiWNetConfig& net = model_->config();
  const int w = static_cast<int>(net.input.width), h = static_cast<int>(net.input.height);
  const int pw = static_cast<int>(net.input.paddedWidth()), ph = static_cast<int>(net.input.paddedHeight());
  std::vector<TrainingExample> batch;
  const auto indices = batchIndices(pool_.size(), train_.batch, step, seed_);
  for (size_t j = 0; j < indices.size(); ++j) {
    const SegmentationPair pair = data_.load(pool_[indices[j]]);
    std::mt19937_64 rng(mixSeed(seed_, 0xA7ull + static_cast<uint64_t>(step), j));
    const AugmentDraw draw = drawAugment(train_.augment, w, h, rng);
    batch.push_back(applyAugment(pair.image_t, pair.image_t1, pair.mask_t, draw, w, h, pw, ph));
  }
  return batch;
}

StepReport Trainer::trainStep() {
  if (step_ >= train_.steps) throw Error("training: all " + std::to_string(train_.steps) + " steps are done");
  std::vector<TrainingExample> batch;
  if (prefetch_.valid() && prefetch_step_ == step_) {
    batch = prefetch_.get();
  } else {
    if (prefetch_.valid()) prefetch_.wait();
    batch = loadBatch(step_);
  }
  if (step_ + 1 < train_.steps) {
    const int64_t next = step_ + 1;
    prefetch_step_ = next;
    prefetch_ = std::async(std::launch::async, [this, next] { return loadBatch(next); });
  }
  std::vector<torch::Tensor> t, t1;
  std::vector<GroundTruth> truth;
  for (auto& ex : batch) {
    t.push_back(ex.rgb_t);
    t1.push_back(ex.rgb_t1);
    truth.push_back(std::move(ex.truth));
  }
  model_->train();
  const torch::Tensor prepared_t = model_->prepare(torch::stack(t));
  const torch::Tensor prepared_t1 = model_->prepare(torch::stack(t1));
  sgd_->zeroGrad();
  const LossTerms loss = model_->loss(prepared_t, prepared_t1, truth);
  loss.total.backward();
  StepReport r;
  r.lr = learningRate(train_, step_);
  r.grad_norm = sgd_->clipGradNorm(train_.grad_clip);
  sgd_->step(r.lr);
  ++step_;
  r.step = step_;
  r.total = loss.total.item<double>();
  r.category = loss.category.item<double>();
  r.mask = loss.mask.item<double>();
  r.positives = loss.num_positive;
  return r;
}

bool Trainer::run(const std::string& checkpoint_path, const std::function<bool()>& stop,
                  const std::function<void(const StepReport&)>& report) {
  Stopwatch since_checkpoint;
  while (step_ < train_.steps) {
    if (stop && stop()) {
      saveCheckpoint(checkpoint_path);
      return false;
    }
    const StepReport r = trainStep();
    if (report) report(r);
    if (train_.checkpoint_minutes > 0 && since_checkpoint.elapsedSeconds() >= 60.0 * train_.checkpoint_minutes) {
      saveCheckpoint(checkpoint_path);
      since_checkpoint.reset();
    }
  }
  saveCheckpoint(checkpoint_path);
  return true;
}

void Trainer::setSteps(int64_t steps) {
  TrainConfig changed = train_;
  changed.steps = steps;
  const std::string why = "cannot change the run from " + std::to_string(train_.steps) + " to " +
                          std::to_string(steps) + " steps at step " + std::to_string(step_);
  if (steps < step_) throw Error(why + ": it is past that already");
  for (int64_t s = 0; s < step_; ++s)
    if (learningRate(changed, s) != learningRate(train_, s))
      throw Error(why + ": step " + std::to_string(s) + " would have had another learning rate");
  train_ = changed;
}

void Trainer::saveCheckpoint(const std::string& path) const {
  CheckpointContents c;
  c.net = model_->config();
  c.train = train_;
  c.seed = seed_;
  c.step = step_;
  c.data_fingerprint = datasetFingerprint(data_);
  for (const auto& [name, tensor] : namedTensors(*model_)) c.tensors.emplace(name, tensor);
  c.momentum = sgd_->momentumBuffers();
  writeCheckpoint(path, c);
}

void Trainer::saveModel(const std::string& path) {
  model_->eval();
  riwnet::saveModel(*model_, path);
  model_->train();
}

}  // namespace riw::riwnet
