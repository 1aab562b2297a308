#pragma once
// State dicts: name -> tensor maps as PyTorch writes them, read from files and copied into modules
// by the full parameter/buffer name, so weights trained in Python (torchvision names) load 1:1.
#include <torch/torch.h>

#include <map>
#include <string>
#include <vector>

namespace riw::riwnet {

/// Reads a state dict saved by Python `torch.save(model.state_dict(), path)` (zip format, pickle
/// protocol 2: the OrderedDict and its _metadata are understood) or by torch::pickle_save of a
/// c10::Dict<std::string, Tensor> (saveStateDict). Returns name -> tensor.
/// Missing file, not a readable archive, or not a dict of tensors -> riw::Error "PATH: ...".
std::map<std::string, torch::Tensor> readStateDict(const std::string& path);

/// Writes the module's parameters and buffers (full names) with torch::pickle_save: readable by
/// readStateDict and by Python's torch.load. Unwritable path -> riw::Error "PATH: ...".
void saveStateDict(const torch::nn::Module& module, const std::string& path);

struct LoadReport {
  std::vector<std::string> loaded;      // module names filled from the file (module order)
  std::vector<std::string> missing;     // module names the file lacks (module order)
  std::vector<std::string> unexpected;  // file names the module lacks, as in the file (sorted)
};

/// Copies matching tensors into `module`: parameters and buffers by full name, `prefix` stripped
/// from the file's names first (e.g. "backbone." or "module."; a file name without the prefix is
/// unexpected). Values are converted to the module tensor's dtype. Shapes are checked before
/// anything is copied: a name present in both with a different shape -> riw::Error
/// "PATH: tensor 'layer1.0.conv1.weight': expected [32, 32, 3, 3], found [64, 64, 3, 3]"
/// and the module is left untouched.
LoadReport loadStateDict(torch::nn::Module& module, const std::map<std::string, torch::Tensor>& tensors,
                         const std::string& path_for_errors, const std::string& prefix = "");

/// "[32, 32, 3, 3]" ("[]" for a scalar), as used in messages.
std::string shapeString(at::IntArrayRef sizes);

}  // namespace riw::riwnet
