#include "checkpoint.hpp"

#include <riw/core/atomic_file.hpp>
#include <riw/core/error.hpp>

#include <torch/serialize.h>

#include <fstream>
#include <iterator>

namespace riw::riwnet {

namespace {

constexpr const char* kFormat = "riwnet-checkpoint";
constexpr int64_t kVersion = 1;

c10::Dict<std::string, torch::Tensor> tensorDict(const std::map<std::string, torch::Tensor>& m) {
  c10::Dict<std::string, torch::Tensor> d;
  for (const auto& [name, t] : m) d.insert(name, t.detach().contiguous());
  return d;
}

std::map<std::string, torch::Tensor> tensorMap(const c10::IValue& v, const std::string& path, const char* entry) {
  if (!v.isGenericDict()) throwFileError(path, 0, std::string("checkpoint entry '") + entry + "' is not a dict");
  std::map<std::string, torch::Tensor> out;
  for (const auto& item : v.toGenericDict()) {
    if (!item.key().isString() || !item.value().isTensor())
      throwFileError(path, 0, std::string("checkpoint entry '") + entry + "' must map names to tensors");
    out.emplace(item.key().toStringRef(), item.value().toTensor());
  }
  return out;
}

}  // namespace

void writeCheckpoint(const std::string& path, const CheckpointContents& c) {
  c10::impl::GenericDict dict(c10::StringType::get(), c10::AnyType::get());
  dict.insert("format", std::string(kFormat));
  dict.insert("version", kVersion);
  dict.insert("config", c.net.toYaml());
  dict.insert("train", c.train.toYaml());
  dict.insert("seed", static_cast<int64_t>(c.seed));
  dict.insert("step", c.step);
  dict.insert("data", c.data_fingerprint);
  dict.insert("tensors", tensorDict(c.tensors));
  dict.insert("momentum", tensorDict(c.momentum));
  const std::vector<char> bytes = torch::pickle_save(c10::IValue(dict));
  writeBytesAtomic(path, bytes.data(), bytes.size());
}

CheckpointContents readCheckpoint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throwFileError(path, 0, "cannot open the checkpoint");
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  c10::IValue value;
  try {
    if (bytes.empty()) throw std::runtime_error("empty file");
    value = torch::pickle_load(bytes);
  } catch (const std::exception& e) {
    const std::string what = e.what();
    throwFileError(path, 0, "not a RiWNet checkpoint (" + what.substr(0, what.find('\n')) + ")");
  }
  if (!value.isGenericDict()) throwFileError(path, 0, "not a RiWNet checkpoint (no dict inside)");
  std::map<std::string, c10::IValue> e;
  for (const auto& item : value.toGenericDict())
    if (item.key().isString()) e.emplace(item.key().toStringRef(), item.value());
  const auto need = [&](const char* key, bool ok) {
    if (!e.count(key) || !ok) throwFileError(path, 0, std::string("not a RiWNet checkpoint (entry '") + key + "' missing or malformed)");
  };
  need("format", e.count("format") && e.at("format").isString() && e.at("format").toStringRef() == kFormat);
  need("version", e.count("version") && e.at("version").isInt() && e.at("version").toInt() == kVersion);
  for (const char* key : {"config", "train", "data"}) need(key, e.count(key) && e.at(key).isString());
  for (const char* key : {"seed", "step"}) need(key, e.count(key) && e.at(key).isInt());
  CheckpointContents c;
  c.net = RiWNetConfig::fromString(e.at("config").toStringRef(), path + " (config)");
  c.train = TrainConfig::fromYaml(ConfigReader::fromString(e.at("train").toStringRef(), path + " (train)").section("train"));
  c.seed = static_cast<uint64_t>(e.at("seed").toInt());
  c.step = e.at("step").toInt();
  if (c.step < 0 || c.step > c.train.steps) throwFileError(path, 0, "checkpoint step out of range");
  c.data_fingerprint = e.at("data").toStringRef();
  need("tensors", e.count("tensors") > 0);
  need("momentum", e.count("momentum") > 0);
  c.tensors = tensorMap(e.at("tensors"), path, "tensors");
  c.momentum = tensorMap(e.at("momentum"), path, "momentum");
  return c;
}

}  // namespace riw::riwnet
