#include <riw/riwnet/state_dict.hpp>

#include <riw/core/error.hpp>

#include "pickle_reader.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

namespace riw::riwnet {

std::string shapeString(at::IntArrayRef sizes) {
  std::ostringstream out;
  out << '[';
  for (size_t i = 0; i < sizes.size(); ++i) out << (i ? ", " : "") << sizes[i];
  out << ']';
  return out.str();
}

std::map<std::string, torch::Tensor> readStateDict(const std::string& path) { return detail::readTensorArchive(path); }

void saveStateDict(const torch::nn::Module& module, const std::string& path) {
  c10::Dict<std::string, torch::Tensor> dict;
  for (const auto& item : module.named_parameters(true)) dict.insert(item.key(), item.value().detach());
  for (const auto& item : module.named_buffers(true)) dict.insert(item.key(), item.value());
  const std::vector<char> bytes = torch::pickle_save(dict);
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throwFileError(path, 0, "cannot write the state dict");
}

LoadReport loadStateDict(torch::nn::Module& module, const std::map<std::string, torch::Tensor>& tensors,
                         const std::string& path_for_errors, const std::string& prefix) {
  LoadReport report;
  std::map<std::string, const torch::Tensor*> by_name;  // file tensors under their module names
  for (const auto& [name, tensor] : tensors) {
    if (name.compare(0, prefix.size(), prefix) == 0)
      by_name.emplace(name.substr(prefix.size()), &tensor);
    else
      report.unexpected.push_back(name);
  }

  // Module targets in module order: parameters, then buffers (BN running statistics).
  std::vector<std::pair<std::string, torch::Tensor>> targets;
  for (const auto& item : module.named_parameters(true)) targets.emplace_back(item.key(), item.value());
  for (const auto& item : module.named_buffers(true)) targets.emplace_back(item.key(), item.value());

  // Check every shape before copying anything, so a bad file leaves the module untouched.
  std::vector<std::pair<torch::Tensor*, const torch::Tensor*>> copies;
  for (auto& [name, target] : targets) {
    const auto it = by_name.find(name);
    if (!target.defined() || it == by_name.end()) {
      report.missing.push_back(name);
      continue;
    }
    const torch::Tensor& source = *it->second;
    if (source.sizes() != target.sizes())
      throwFileError(path_for_errors, 0,
                     "tensor '" + name + "': expected " + shapeString(target.sizes()) + ", found " + shapeString(source.sizes()));
    copies.emplace_back(&target, &source);
    report.loaded.push_back(name);
    by_name.erase(it);
  }
  for (const auto& [name, tensor] : by_name) report.unexpected.push_back(prefix + name);
  std::sort(report.unexpected.begin(), report.unexpected.end());

  torch::NoGradGuard no_grad;  // parameters are leaves that require grad: copy outside autograd
  for (auto& [target, source] : copies) target->copy_(*source);
  return report;
}

}  // namespace riw::riwnet
