#pragma once
// Internal: training checkpoints. A checkpoint is what torch::pickle_save writes, a dict
//   {"format": "riwnet-checkpoint", "version": 1, "config": <RiWNetConfig YAML>,
//    "train": <TrainConfig YAML>, "seed": int, "step": int, "data": <dataset fingerprint>,
//    "tensors": {name: tensor}, "momentum": {name: tensor}}
// written atomically, so an interrupted save leaves the previous checkpoint intact.
#include <riw/riwnet/config.hpp>
#include <riw/riwnet/train_config.hpp>

#include <torch/torch.h>

#include <cstdint>
#include <map>
#include <string>

namespace riw::riwnet {

struct CheckpointContents {
  RiWNetConfig net;
  TrainConfig train;
  uint64_t seed = 0;
  int64_t step = 0;
  std::string data_fingerprint;
  std::map<std::string, torch::Tensor> tensors, momentum;
};

void writeCheckpoint(const std::string& path, const CheckpointContents& c);
/// Throws riw::Error naming the file when it is not a checkpoint or an entry is malformed.
CheckpointContents readCheckpoint(const std::string& path);

}  // namespace riw::riwnet
