#pragma once
// Training options: the `train` section of a riwnet.yaml (the network sections are read by
// RiWNetConfig from the same file). Defaults are the paper's (SGD, lr 0.001, momentum 0.9,
// weight decay 1e-5, batch 2) plus SOLOv2's schedule: linear warm-up, then x0.1 at 3/4 and
// 11/12 of the steps (its 1x schedule decays at epochs 27 and 33 of 36).
#include <riw/core/config.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace riw::riwnet {

struct AugmentConfig {
  double scale_min = 0.8, scale_max = 1.25;  // image scale relative to the input size
  double flip_probability = 0.5;             // both frames and the mask flip together
  double brightness = 0.3;                   // factor drawn from [1 - b, 1 + b]
  double contrast = 0.3;                     // same, about the image mean
  double saturation = 0.3;                   // same, about the grey value
  double hue = 0.03;                         // hue shift, fraction of the colour circle
};

struct TrainConfig {
  int64_t steps = 18000;          // optimiser steps
  int64_t batch = 2;              // frame pairs per step
  double lr = 0.001;
  double momentum = 0.9;
  double weight_decay = 1e-5;
  int64_t warmup_steps = 500;     // lr ramps linearly from lr * warmup_ratio to lr
  double warmup_ratio = 1.0 / 3.0;
  std::vector<double> decay_at{0.75, 11.0 / 12.0};  // fractions of `steps`
  double decay_factor = 0.1;
  double grad_clip = 35.0;        // max global gradient L2 norm (SOLOv2's), 0 = off
  double checkpoint_minutes = 5.0;
  int64_t log_every = 20;         // steps between progress lines
  int64_t threads = 0;            // 0 = every core
  /// Draw each of the paper's weather subsets (clear, fog, rain, illumination) equally often
  /// instead of each sample equally often (synth-dataset has three illumination variants, so
  /// mixed training otherwise sees fog in 1 of 6 draws).
  bool balance_subsets = false;
  AugmentConfig augment;

  /// Reads the keys present in `reader` (the `train` section); errors name file and line.
  static TrainConfig fromYaml(ConfigReader reader);
  std::string toYaml() const;
  void validate() const;
};

/// Learning rate at optimiser step `step` (0-based): warm-up, then step decay.
double learningRate(const TrainConfig& config, int64_t step);

}  // namespace riw::riwnet
