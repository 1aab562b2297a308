#pragma once
// RiWNet model files and TorchScript export.
//
// A model file is what torch::pickle_save writes (Python's torch.load reads it too): a dict
//   {"format": "riwnet", "version": 1, "config": <RiWNetConfig YAML>, "tensors": {name: tensor}}
// with every parameter and buffer under its module path (e.g. "backbone.layer1.0.conv1.weight").
#include <riw/riwnet/riwnet.hpp>
#include <riw/riwnet/state_dict.hpp>

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace riw::riwnet {

/// Writes config + weights atomically (temp file + rename).
void saveModel(RiWNetImpl& model, const std::string& path);

/// Reads a model file: the network of its config with its weights. Not a model file, a bad
/// config or tensors that do not fit -> riw::Error with one line naming the file (and the tensor).
RiWNet loadModel(const std::string& path);

/// Only the config of a model file.
RiWNetConfig readModelConfig(const std::string& path);

/// Loads the weights of a model file into `model`, whose architecture must match the file's
/// tensors exactly; the first mismatch fails: "FILE: tensor 'NAME': expected [..], found [..]".
void loadWeights(RiWNetImpl& model, const std::string& path);

/// Copies `tensors` into model's parameters and buffers, requiring the same names and shapes
/// (errors name `source`).
void assignTensors(torch::nn::Module& model, const std::map<std::string, torch::Tensor>& tensors, const std::string& source);

/// Every parameter, then every buffer, by full name in module order.
std::vector<std::pair<std::string, torch::Tensor>> namedTensors(const torch::nn::Module& model);

/// Exports the whole model (preprocessing, network traced at the configured input size, the
/// SOLOv2 post-processing as TorchScript) so the `torchscript` segmenter runs it unchanged:
/// forward(image_t [1,3,H,W], image_t1 [1,3,H,W]) RGB in [0,1] -> (soft masks [N, h, w] at the
/// configured input size, scores [N]), where the segmenter resizes the masks to H x W.
void exportTorchScript(RiWNetImpl& model, const std::string& path);

}  // namespace riw::riwnet
