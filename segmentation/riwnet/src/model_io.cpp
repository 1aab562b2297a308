#include <riw/core/atomic_file.hpp>
#include <riw/core/error.hpp>
#include <riw/riwnet/model_io.hpp>

#include <torch/serialize.h>

#include <fstream>
#include <iterator>
#include <set>

namespace riw::riwnet {

namespace {

constexpr const char* kFormat = "riwnet";
constexpr int64_t kVersion = 1;

std::string firstLine(const std::string& s) { return s.substr(0, s.find('\n')); }

using Entries = std::map<std::string, c10::IValue>;

/// The top-level entries of a model file, checked for the RiWNet layout.
Entries readModelDict(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throwFileError(path, 0, "cannot open model file");
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.empty()) throwFileError(path, 0, "model file is empty");
  c10::IValue value;
  try {
    value = torch::pickle_load(bytes);
  } catch (const std::exception& e) {
    throwFileError(path, 0, "not a RiWNet model file (" + firstLine(e.what()) + ")");
  }
  if (!value.isGenericDict()) throwFileError(path, 0, "not a RiWNet model file (no dict inside)");
  Entries entries;
  for (const auto& item : value.toGenericDict())
    if (item.key().isString()) entries.emplace(item.key().toStringRef(), item.value());
  const auto has = [&entries](const char* key) { return entries.count(key) > 0; };
  if (!has("format") || !entries.at("format").isString() || entries.at("format").toStringRef() != kFormat)
    throwFileError(path, 0, "not a RiWNet model file (no format 'riwnet' entry)");
  if (!has("version") || !entries.at("version").isInt() || entries.at("version").toInt() != kVersion)
    throwFileError(path, 0, "unsupported RiWNet model file version");
  if (!has("config") || !entries.at("config").isString()) throwFileError(path, 0, "RiWNet model file without a config");
  if (!has("tensors") || !entries.at("tensors").isGenericDict()) throwFileError(path, 0, "RiWNet model file without tensors");
  return entries;
}

std::map<std::string, torch::Tensor> tensorsOf(const Entries& entries, const std::string& path) {
  std::map<std::string, torch::Tensor> tensors;
  for (const auto& item : entries.at("tensors").toGenericDict()) {
    if (!item.key().isString() || !item.value().isTensor()) throwFileError(path, 0, "RiWNet model file: tensors must map names to tensors");
    tensors.emplace(item.key().toStringRef(), item.value().toTensor());
  }
  return tensors;
}

}  // namespace

std::vector<std::pair<std::string, torch::Tensor>> namedTensors(const torch::nn::Module& model) {
  std::vector<std::pair<std::string, torch::Tensor>> out;
  for (const auto& p : model.named_parameters(true)) out.emplace_back(p.key(), p.value());
  for (const auto& b : model.named_buffers(true)) out.emplace_back(b.key(), b.value());
  return out;
}

void assignTensors(torch::nn::Module& model, const std::map<std::string, torch::Tensor>& tensors, const std::string& source) {
  const auto own = namedTensors(model);  // module order: the first mismatch is the earliest layer
  std::set<std::string> own_names;
  for (const auto& entry : own) own_names.insert(entry.first);
  for (const auto& [name, target] : own) {
    const auto it = tensors.find(name);
    if (it == tensors.end())
      throwFileError(source, 0, "tensor '" + name + "': expected " + shapeString(target.sizes()) + ", found none");
    if (it->second.sizes() != target.sizes())
      throwFileError(source, 0, "tensor '" + name + "': expected " + shapeString(target.sizes()) + ", found " +
                                    shapeString(it->second.sizes()));
    if (it->second.scalar_type() != target.scalar_type())
      throwFileError(source, 0, "tensor '" + name + "': expected type " + std::string(c10::toString(target.scalar_type())) +
                                    ", found " + c10::toString(it->second.scalar_type()));
  }
  for (const auto& [name, tensor] : tensors)
    if (!own_names.count(name)) throwFileError(source, 0, "tensor '" + name + "' " + shapeString(tensor.sizes()) + " is not part of this architecture");
  torch::NoGradGuard no_grad;
  for (const auto& [name, target] : own) target.copy_(tensors.at(name));
}

void saveModel(RiWNetImpl& model, const std::string& path) {
  c10::Dict<std::string, torch::Tensor> tensors;
  for (const auto& [name, t] : namedTensors(model)) tensors.insert(name, t.detach().contiguous());
  c10::impl::GenericDict dict(c10::StringType::get(), c10::AnyType::get());
  dict.insert("format", std::string(kFormat));
  dict.insert("version", kVersion);
  dict.insert("config", model.config().toYaml());
  dict.insert("tensors", tensors);
  const std::vector<char> bytes = torch::pickle_save(c10::IValue(dict));
  writeBytesAtomic(path, bytes.data(), bytes.size());
}

RiWNetConfig readModelConfig(const std::string& path) {
  const auto dict = readModelDict(path);
  return RiWNetConfig::fromString(dict.at("config").toStringRef(), path + " (config)");
}

RiWNet loadModel(const std::string& path) {
  const auto dict = readModelDict(path);
  RiWNet model(RiWNetConfig::fromString(dict.at("config").toStringRef(), path + " (config)"));
  assignTensors(*model, tensorsOf(dict, path), path);
  return model;
}

void loadWeights(RiWNetImpl& model, const std::string& path) {
  assignTensors(model, tensorsOf(readModelDict(path), path), path);
}

}  // namespace riw::riwnet
