#include <riw/core/error.hpp>
#include <riw/riwnet/train_config.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace riw::riwnet {

namespace {

/// Shortest decimal text that reads back to exactly `v` (the checkpoint compares configs).
std::string exact(double v) {
  char buf[40];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

}  // namespace

TrainConfig TrainConfig::fromYaml(ConfigReader r) {
  TrainConfig c;
  r.get("steps", c.steps, int64_t{1}, int64_t{100000000});
  r.get("batch", c.batch, int64_t{1}, int64_t{256});
  r.get("lr", c.lr, 0.0, 10.0).get("momentum", c.momentum, 0.0, 0.999).get("weight_decay", c.weight_decay, 0.0, 1.0);
  r.get("warmup_steps", c.warmup_steps, int64_t{0}, int64_t{100000000}).get("warmup_ratio", c.warmup_ratio, 0.0, 1.0);
  r.get("decay_at", c.decay_at).get("decay_factor", c.decay_factor, 0.0, 1.0);
  for (double f : c.decay_at)
    if (!(f > 0 && f < 1)) r.failKey("decay_at", "'train.decay_at' holds fractions of the steps in (0, 1)");
  r.get("grad_clip", c.grad_clip, 0.0, 1e9).get("checkpoint_minutes", c.checkpoint_minutes, 0.0, 1e6);
  r.get("log_every", c.log_every, int64_t{1}, int64_t{1000000}).get("threads", c.threads, int64_t{0}, int64_t{1024});
  r.get("balance_subsets", c.balance_subsets);
  ConfigReader a = r.section("augment");
  a.get("scale_min", c.augment.scale_min, 0.1, 4.0).get("scale_max", c.augment.scale_max, 0.1, 4.0);
  if (c.augment.scale_max < c.augment.scale_min) a.failKey("scale_max", "'train.augment.scale_max' < scale_min");
  a.get("flip_probability", c.augment.flip_probability, 0.0, 1.0);
  a.get("brightness", c.augment.brightness, 0.0, 1.0).get("contrast", c.augment.contrast, 0.0, 1.0);
  a.get("saturation", c.augment.saturation, 0.0, 1.0).get("hue", c.augment.hue, 0.0, 0.5);
  return c;
}

std::string TrainConfig::toYaml() const {
  std::ostringstream s;
  s << "train:\n  steps: " << steps << "\n  batch: " << batch << "\n  lr: " << exact(lr) << "\n  momentum: " << exact(momentum)
    << "\n  weight_decay: " << exact(weight_decay) << "\n  warmup_steps: " << warmup_steps
    << "\n  warmup_ratio: " << exact(warmup_ratio) << "\n  decay_at: [";
  for (size_t i = 0; i < decay_at.size(); ++i) s << (i ? ", " : "") << exact(decay_at[i]);
  s << "]\n  decay_factor: " << exact(decay_factor) << "\n  grad_clip: " << exact(grad_clip)
    << "\n  checkpoint_minutes: " << exact(checkpoint_minutes) << "\n  log_every: " << log_every
    << "\n  threads: " << threads << "\n  balance_subsets: " << (balance_subsets ? "true" : "false")
    << "\n  augment:\n    scale_min: " << exact(augment.scale_min)
    << "\n    scale_max: " << exact(augment.scale_max) << "\n    flip_probability: " << exact(augment.flip_probability)
    << "\n    brightness: " << exact(augment.brightness) << "\n    contrast: " << exact(augment.contrast)
    << "\n    saturation: " << exact(augment.saturation) << "\n    hue: " << exact(augment.hue) << "\n";
  return s.str();
}

void TrainConfig::validate() const {
  if (steps < 1 || batch < 1) throw Error("train: steps and batch must be positive");
  if (augment.scale_max < augment.scale_min) throw Error("train: augment.scale_max < scale_min");
}

double learningRate(const TrainConfig& c, int64_t step) {
  double lr = c.lr;
  for (double f : c.decay_at)
    if (static_cast<double>(step) >= std::floor(f * static_cast<double>(c.steps))) lr *= c.decay_factor;
  if (step < c.warmup_steps) {
    // mmcv's linear warm-up: factor 1 - (1 - ratio) * (1 - step / warmup).
    const double k = 1.0 - (1.0 - c.warmup_ratio) * (1.0 - static_cast<double>(step) / static_cast<double>(c.warmup_steps));
    lr *= k;
  }
  return lr;
}

}  // namespace riw::riwnet
