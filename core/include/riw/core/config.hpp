#pragma once
// YAML configuration: every module has one config struct with defaults; a ConfigReader fills
// the fields present in the file, checks ranges, and rejects keys nobody read, naming them.
#include <yaml-cpp/yaml.h>

#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <riw/core/error.hpp>

namespace riw {

class ConfigReader {
 public:
  /// Loads a YAML file (errors name the file and line).
  static ConfigReader fromFile(const std::string& path);
  /// Parses YAML text; `source` names it in errors.
  static ConfigReader fromString(const std::string& yaml, const std::string& source = "<config>");
  /// An empty reader (all defaults).
  ConfigReader() = default;

  /// Sub-section `key` (absent -> empty reader, all defaults).
  ConfigReader section(const std::string& key);

  /// Reads `key` into value when present; keeps the default otherwise.
  template <typename T>
  ConfigReader& get(const std::string& key, T& value) {
    if (!node_ || !node_.IsMap()) return *this;
    markRead(key);
    const YAML::Node child = node_[key];
    if (!child) return *this;
    try {
      value = child.as<T>();
    } catch (const YAML::Exception&) {
      fail(child, "bad value for '" + path(key) + "'");
    }
    return *this;
  }
  /// Like get, then checks lo <= value <= hi.
  template <typename T>
  ConfigReader& get(const std::string& key, T& value, T lo, T hi) {
    get(key, value);
    if (!(value >= lo && value <= hi)) {  // written so that NaN fails too
      std::ostringstream msg;
      msg << "'" << path(key) << "' = " << value << " is out of range [" << lo << ", " << hi << "]";
      failKey(key, msg.str());
    }
    return *this;
  }
  /// Reads a string that must be one of `allowed`; another value fails naming file, line and the choices.
  ConfigReader& getChoice(const std::string& key, std::string& value, const std::vector<std::string>& allowed);
  /// Throws riw::Error "file:line: message" at `key` (the section's line when the key is absent).
  [[noreturn]] void failKey(const std::string& key, const std::string& msg) const;
  /// Throws riw::Error "file:line: unknown key 'a.b'" for the first key never read, in this
  /// reader and all sections taken from it.
  void finish() const;

 private:
  ConfigReader(YAML::Node node, std::string source, std::string prefix, std::shared_ptr<std::set<std::string>> read);
  void markRead(const std::string& key);
  std::string path(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  [[noreturn]] void fail(const YAML::Node& at, const std::string& msg) const;
  void checkUnknown(const YAML::Node& node, const std::string& prefix) const;

  YAML::Node node_;
  YAML::Node root_;
  std::string source_;
  std::string prefix_;
  std::shared_ptr<std::set<std::string>> read_ = std::make_shared<std::set<std::string>>();
};

}  // namespace riw
