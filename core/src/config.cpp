#include <riw/core/config.hpp>

namespace riw {

namespace {
long lineOf(const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  return m.line >= 0 ? m.line + 1 : 0;
}
}  // namespace

ConfigReader::ConfigReader(YAML::Node node, std::string source, std::string prefix,
                           std::shared_ptr<std::set<std::string>> read)
    : node_(node), source_(std::move(source)), prefix_(std::move(prefix)), read_(std::move(read)) {}

ConfigReader ConfigReader::fromFile(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throwFileError(path, 0, "cannot open config file");
  } catch (const YAML::Exception& e) {
    throwFileError(path, e.mark.line >= 0 ? e.mark.line + 1 : 0, e.msg);
  }
  if (root && !root.IsNull() && !root.IsMap()) throwFileError(path, lineOf(root), "config must be a YAML mapping");
  ConfigReader r(root, path, "", std::make_shared<std::set<std::string>>());
  r.root_ = root;
  return r;
}

ConfigReader ConfigReader::fromString(const std::string& yaml, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throwFileError(source, e.mark.line >= 0 ? e.mark.line + 1 : 0, e.msg);
  }
  if (root && !root.IsNull() && !root.IsMap()) throwFileError(source, lineOf(root), "config must be a YAML mapping");
  ConfigReader r(root, source, "", std::make_shared<std::set<std::string>>());
  r.root_ = root;
  return r;
}

ConfigReader ConfigReader::section(const std::string& key) {
  read_->insert("section:" + path(key));
  markRead(key);
  YAML::Node child;
  if (node_ && node_.IsMap() && node_[key]) {
    child = node_[key];
    if (!child.IsMap() && !child.IsNull()) fail(child, "'" + path(key) + "' must be a mapping");
  }
  ConfigReader r(child, source_, path(key), read_);
  r.root_ = root_;
  return r;
}

ConfigReader& ConfigReader::getChoice(const std::string& key, std::string& value, const std::vector<std::string>& allowed) {
  get(key, value);
  for (const std::string& a : allowed)
    if (a == value) return *this;
  std::string known;
  for (const std::string& a : allowed) known += (known.empty() ? "" : ", ") + a;
  failKey(key, "'" + path(key) + "' = '" + value + "' is not one of: " + known);
}

void ConfigReader::markRead(const std::string& key) { read_->insert(path(key)); }

void ConfigReader::fail(const YAML::Node& at, const std::string& msg) const { throwFileError(source_, lineOf(at), msg); }

void ConfigReader::failKey(const std::string& key, const std::string& msg) const {
  if (node_ && node_.IsMap() && node_[key]) fail(node_[key], msg);
  throwFileError(source_, 0, msg);
}

void ConfigReader::checkUnknown(const YAML::Node& node, const std::string& prefix) const {
  if (!node || !node.IsMap()) return;
  for (const auto& kv : node) {
    // A key that is itself a map or a list ({a: 1}: 2) has no name to look up.
    if (!kv.first.IsScalar()) throwFileError(source_, lineOf(kv.first), "a key must be a plain name, not a map or list");
    const std::string key = kv.first.Scalar();
    const std::string full = prefix.empty() ? key : prefix + "." + key;
    if (!read_->count(full)) throwFileError(source_, lineOf(kv.first), "unknown key '" + full + "'");
    if (read_->count("section:" + full)) checkUnknown(kv.second, full);
  }
}

void ConfigReader::finish() const {
  // Always check from the root so sections share one verdict.
  checkUnknown(root_ ? root_ : node_, root_ ? "" : prefix_);
}

}  // namespace riw
