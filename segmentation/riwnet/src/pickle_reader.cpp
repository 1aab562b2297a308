#include "pickle_reader.hpp"

#include <riw/core/error.hpp>

#include <caffe2/serialize/inline_container.h>

#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <unordered_map>
#include <utility>
#include <vector>

namespace riw::riwnet::detail {

namespace {

// The values a state-dict pickle holds. Containers are shared (memo references alias them).
struct PyValue;
using PyRef = std::shared_ptr<PyValue>;
struct PyValue {
  enum class Kind { kNone, kBool, kInt, kString, kTuple, kList, kDict, kTensor, kGlobal };
  explicit PyValue(Kind k) : kind(k) {}
  Kind kind;
  int64_t integer = 0;       // kBool, kInt
  std::string text;          // kString; kGlobal: "module.name"
  std::vector<PyRef> items;  // kTuple, kList; kDict: key0, value0, key1, value1, ...
  torch::Tensor tensor;      // kTensor; a storage is a 1-D tensor over all its elements
};

const char* kindName(PyValue::Kind kind) {
  switch (kind) {
    case PyValue::Kind::kNone: return "None";
    case PyValue::Kind::kBool: return "bool";
    case PyValue::Kind::kInt: return "int";
    case PyValue::Kind::kString: return "str";
    case PyValue::Kind::kTuple: return "tuple";
    case PyValue::Kind::kList: return "list";
    case PyValue::Kind::kDict: return "dict";
    case PyValue::Kind::kTensor: return "tensor";
    case PyValue::Kind::kGlobal: return "global";
  }
  return "?";
}

/// torch.<Name>Storage -> element type, for the storage references of the persistent ids.
c10::optional<c10::ScalarType> storageType(const std::string& global) {
  static const std::pair<const char*, c10::ScalarType> kTypes[] = {
      {"torch.FloatStorage", c10::kFloat},   {"torch.DoubleStorage", c10::kDouble},
      {"torch.HalfStorage", c10::kHalf},     {"torch.BFloat16Storage", c10::kBFloat16},
      {"torch.LongStorage", c10::kLong},     {"torch.IntStorage", c10::kInt},
      {"torch.ShortStorage", c10::kShort},   {"torch.CharStorage", c10::kChar},
      {"torch.ByteStorage", c10::kByte},     {"torch.BoolStorage", c10::kBool},
      {"torch.UntypedStorage", c10::kByte}};
  for (const auto& [name, type] : kTypes)
    if (global == name) return type;
  return c10::nullopt;
}

using StorageLoader = std::function<torch::Tensor(const std::string& key, c10::ScalarType type, int64_t numel)>;

/// Pickle protocol 2, the opcodes CPython's pickler and LibTorch's Pickler emit for a dict of
/// tensors (opcode meanings: CPython Lib/pickletools.py).
class Unpickler {
 public:
  Unpickler(const char* data, size_t size, StorageLoader load_storage, std::string path)
      : data_(data), size_(size), load_storage_(std::move(load_storage)), path_(std::move(path)) {}

  PyRef run() {
    if (readByte() != 0x80) fail("not a pickle (no PROTO opcode)");
    const int protocol = readByte();
    if (protocol != 2) fail("pickle protocol " + std::to_string(protocol) + " (torch.save writes 2)");
    for (;;) {
      const uint8_t op = readByte();
      switch (op) {
        case '.':  // STOP
          if (stack_.size() != 1) fail("malformed pickle (" + std::to_string(stack_.size()) + " values at STOP)");
          return stack_.back();
        case '(': marks_.push_back(stack_.size()); break;  // MARK
        case 'N': push(PyValue::Kind::kNone); break;
        case 0x88: push(PyValue::Kind::kBool)->integer = 1; break;  // NEWTRUE
        case 0x89: push(PyValue::Kind::kBool); break;               // NEWFALSE
        case 'K': push(PyValue::Kind::kInt)->integer = readLE<uint8_t>(); break;   // BININT1
        case 'M': push(PyValue::Kind::kInt)->integer = readLE<uint16_t>(); break;  // BININT2
        case 'J': push(PyValue::Kind::kInt)->integer = readLE<int32_t>(); break;   // BININT
        case 0x8a: push(PyValue::Kind::kInt)->integer = readLong1(); break;        // LONG1
        case 'X': push(PyValue::Kind::kString)->text = readBytes(readLE<uint32_t>()); break;  // BINUNICODE
        case 'c': {  // GLOBAL "module\nname\n"
          std::string module = readLine();
          push(PyValue::Kind::kGlobal)->text = module + "." + readLine();
        } break;
        case 'q': memo_[readLE<uint8_t>()] = top(); break;   // BINPUT
        case 'r': memo_[readLE<uint32_t>()] = top(); break;  // LONG_BINPUT
        case 'h': stack_.push_back(memoGet(readLE<uint8_t>())); break;   // BINGET
        case 'j': stack_.push_back(memoGet(readLE<uint32_t>())); break;  // LONG_BINGET
        case ')': push(PyValue::Kind::kTuple); break;                      // EMPTY_TUPLE
        case 't': push(PyValue::Kind::kTuple)->items = popToMark(); break;  // TUPLE
        case 0x85: case 0x86: case 0x87: {  // TUPLE1..3
          const size_t n = op - 0x84;
          if (stack_.size() < n) fail("malformed pickle (tuple of missing values)");
          std::vector<PyRef> items(stack_.end() - static_cast<std::ptrdiff_t>(n), stack_.end());
          stack_.resize(stack_.size() - n);
          push(PyValue::Kind::kTuple)->items = std::move(items);
        } break;
        case ']': push(PyValue::Kind::kList); break;  // EMPTY_LIST
        case '}': push(PyValue::Kind::kDict); break;  // EMPTY_DICT
        case 'a': {  // APPEND
          PyRef value = pop();
          expect(top(), PyValue::Kind::kList, "APPEND target")->items.push_back(std::move(value));
        } break;
        case 'e': {  // APPENDS
          std::vector<PyRef> values = popToMark();
          auto& items = expect(top(), PyValue::Kind::kList, "APPENDS target")->items;
          items.insert(items.end(), values.begin(), values.end());
        } break;
        case 's': {  // SETITEM
          PyRef value = pop();
          PyRef key = pop();
          auto& items = expect(top(), PyValue::Kind::kDict, "SETITEM target")->items;
          items.push_back(std::move(key));
          items.push_back(std::move(value));
        } break;
        case 'u': {  // SETITEMS
          std::vector<PyRef> pairs = popToMark();
          if (pairs.size() % 2 != 0) fail("malformed pickle (odd SETITEMS)");
          auto& items = expect(top(), PyValue::Kind::kDict, "SETITEMS target")->items;
          items.insert(items.end(), pairs.begin(), pairs.end());
        } break;
        case 'R': reduce(); break;
        case 'b': {  // BUILD: only an OrderedDict's attributes (state_dict()._metadata), not entries
          pop();
          expect(top(), PyValue::Kind::kDict, "BUILD target");
        } break;
        case 'Q': persistentLoad(); break;  // BINPERSID
        default: {
          char hex[8];
          std::snprintf(hex, sizeof hex, "0x%02x", op);
          fail(std::string("unsupported pickle opcode ") + hex);
        }
      }
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throwFileError(path_, 0, what); }

  uint8_t readByte() { return readLE<uint8_t>(); }
  template <typename T>
  T readLE() {  // pickle integers are little-endian, as are all hosts LibTorch supports
    if (size_ - pos_ < sizeof(T)) fail("truncated pickle");
    T value;
    std::memcpy(&value, data_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  std::string readBytes(size_t n) {
    if (size_ - pos_ < n) fail("truncated pickle");
    std::string s(data_ + pos_, n);
    pos_ += n;
    return s;
  }
  std::string readLine() {
    const void* end = std::memchr(data_ + pos_, '\n', size_ - pos_);
    if (end == nullptr) fail("truncated pickle");
    std::string s(data_ + pos_, static_cast<const char*>(end));
    pos_ += s.size() + 1;
    return s;
  }
  int64_t readLong1() {  // little-endian two's complement of n <= 8 bytes
    const uint8_t n = readByte();
    if (n > 8) fail("integer wider than 64 bits");
    uint64_t bits = 0;
    for (uint8_t i = 0; i < n; ++i) bits |= uint64_t{readByte()} << (8 * i);
    if (n > 0 && n < 8 && (bits >> (8 * n - 1)) & 1u) bits |= ~uint64_t{0} << (8 * n);
    return static_cast<int64_t>(bits);
  }

  PyValue* push(PyValue::Kind kind) {
    stack_.push_back(std::make_shared<PyValue>(kind));
    return stack_.back().get();
  }
  const PyRef& top() const {
    if (stack_.empty()) fail("malformed pickle (empty stack)");
    return stack_.back();
  }
  PyRef pop() {
    PyRef v = top();
    stack_.pop_back();
    return v;
  }
  std::vector<PyRef> popToMark() {
    if (marks_.empty() || marks_.back() > stack_.size()) fail("malformed pickle (no MARK)");
    const auto first = stack_.begin() + static_cast<std::ptrdiff_t>(marks_.back());
    std::vector<PyRef> items(first, stack_.end());
    stack_.erase(first, stack_.end());
    marks_.pop_back();
    return items;
  }
  PyRef memoGet(uint32_t id) const {
    const auto it = memo_.find(id);
    if (it == memo_.end()) fail("malformed pickle (memo " + std::to_string(id) + " unset)");
    return it->second;
  }
  PyValue* expect(const PyRef& v, PyValue::Kind kind, const char* what) const {
    if (v->kind != kind)
      fail(std::string("malformed pickle (") + what + " is a " + kindName(v->kind) + ", expected " + kindName(kind) + ")");
    return v.get();
  }
  std::vector<int64_t> intTuple(const PyRef& v, const char* what) const {
    std::vector<int64_t> out;
    for (const PyRef& item : expect(v, PyValue::Kind::kTuple, what)->items)
      out.push_back(expect(item, PyValue::Kind::kInt, what)->integer);
    return out;
  }

  /// REDUCE: callable(*args) for the few callables a state dict uses.
  void reduce() {
    const PyRef args = pop();
    const std::string callable = expect(pop(), PyValue::Kind::kGlobal, "REDUCE callable")->text;
    const auto& a = expect(args, PyValue::Kind::kTuple, "REDUCE arguments")->items;
    if (callable == "collections.OrderedDict") {  // state_dict() itself and each tensor's hooks
      push(PyValue::Kind::kDict);
    } else if (callable == "torch._utils._rebuild_tensor_v2") {
      // (storage, storage_offset, size, stride, requires_grad, backward_hooks[, metadata])
      if (a.size() < 4) fail("malformed tensor (" + std::to_string(a.size()) + " rebuild arguments)");
      const torch::Tensor& storage = expect(a[0], PyValue::Kind::kTensor, "tensor storage")->tensor;
      const int64_t offset = expect(a[1], PyValue::Kind::kInt, "tensor offset")->integer;
      const std::vector<int64_t> sizes = intTuple(a[2], "tensor size"), strides = intTuple(a[3], "tensor stride");
      if (sizes.size() != strides.size()) fail("malformed tensor (size and stride differ in length)");
      int64_t last = offset;  // the highest element index the view touches must lie in the storage
      for (size_t d = 0; d < sizes.size(); ++d) {
        if (sizes[d] < 0 || strides[d] < 0) fail("malformed tensor (negative size or stride)");
        if (sizes[d] == 0) last = -1;
        if (last >= 0) last += (sizes[d] - 1) * strides[d];
      }
      if (offset < 0 || last >= storage.numel()) fail("malformed tensor (view outside its storage)");
      push(PyValue::Kind::kTensor)->tensor = storage.as_strided(sizes, strides, offset);
    } else if (callable == "torch._utils._rebuild_parameter" || callable == "torch.jit._pickle.restore_type_tag") {
      // (tensor, requires_grad, hooks) from state_dict(keep_vars=True); (dict, "Dict[str, Tensor]") from LibTorch
      if (a.empty()) fail("malformed pickle (" + callable + " without arguments)");
      stack_.push_back(a[0]);
    } else {
      fail("unsupported Python object '" + callable + "' (expected a state dict of tensors)");
    }
  }

  /// BINPERSID: ('storage', torch.<Type>Storage, key, location, numel) -> the storage's elements.
  void persistentLoad() {
    const PyRef pid = pop();
    const auto& id = expect(pid, PyValue::Kind::kTuple, "persistent id")->items;
    if (id.size() < 5 || id[0]->kind != PyValue::Kind::kString || id[0]->text != "storage")
      fail("malformed pickle (persistent id is not a storage reference)");
    const std::string& type_name = expect(id[1], PyValue::Kind::kGlobal, "storage type")->text;
    const auto type = storageType(type_name);
    if (!type) fail("unsupported storage type '" + type_name + "'");
    const std::string& key = expect(id[2], PyValue::Kind::kString, "storage key")->text;
    const int64_t numel = expect(id[4], PyValue::Kind::kInt, "storage size")->integer;
    if (numel < 0) fail("malformed pickle (negative storage size)");
    push(PyValue::Kind::kTensor)->tensor = load_storage_(key, *type, numel);
  }

  const char* data_;
  size_t size_;
  size_t pos_ = 0;
  StorageLoader load_storage_;
  std::string path_;
  std::vector<PyRef> stack_;
  std::vector<size_t> marks_;
  std::unordered_map<uint32_t, PyRef> memo_;
};

std::string firstLine(const std::string& s) { return s.substr(0, s.find('\n')); }

}  // namespace

std::map<std::string, torch::Tensor> readTensorArchive(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throwFileError(path, 0, "no such file");
  std::unique_ptr<caffe2::serialize::PyTorchStreamReader> archive;
  try {
    archive = std::make_unique<caffe2::serialize::PyTorchStreamReader>(path);
  } catch (const c10::Error& e) {
    throwFileError(path, 0, "not a PyTorch archive (zip from torch.save): " + firstLine(e.what_without_backtrace()));
  }
  if (!archive->hasRecord("data.pkl")) throwFileError(path, 0, "not a torch.save archive (no data.pkl)");

  // Each storage is one record "data/<key>", read once; tensors are views into it (no copy).
  std::unordered_map<std::string, torch::Tensor> storages;
  auto load_storage = [&](const std::string& key, c10::ScalarType type, int64_t numel) {
    if (const auto it = storages.find(key); it != storages.end()) return it->second;
    const std::string record = "data/" + key;
    if (!archive->hasRecord(record)) throwFileError(path, 0, "storage record '" + record + "' is missing");
    auto [data, bytes] = archive->getRecord(record);
    const size_t needed = static_cast<size_t>(numel) * c10::elementSize(type);
    if (bytes < needed)
      throwFileError(path, 0, "storage '" + key + "' holds " + std::to_string(bytes) + " bytes, expected " + std::to_string(needed));
    c10::Storage storage(c10::Storage::use_byte_size_t(), needed, std::move(data), nullptr, false);
    torch::Tensor t = torch::empty({0}, torch::TensorOptions().dtype(type)).set_(storage, 0, {numel}, {1});
    storages.emplace(key, t);
    return t;
  };

  const auto [pickle, pickle_size] = archive->getRecord("data.pkl");
  const PyRef root = Unpickler(static_cast<const char*>(pickle.get()), pickle_size, load_storage, path).run();
  if (root->kind != PyValue::Kind::kDict)
    throwFileError(path, 0, std::string("not a dict of tensors (the file holds a ") + kindName(root->kind) + ")");
  std::map<std::string, torch::Tensor> tensors;
  for (size_t i = 0; i + 1 < root->items.size(); i += 2) {
    const PyValue& key = *root->items[i];
    const PyValue& value = *root->items[i + 1];
    if (key.kind != PyValue::Kind::kString)
      throwFileError(path, 0, std::string("not a dict of tensors (a key is a ") + kindName(key.kind) + ")");
    if (value.kind != PyValue::Kind::kTensor)
      throwFileError(path, 0, "not a dict of tensors ('" + key.text + "' is a " + kindName(value.kind) + ")");
    tensors[key.text] = value.tensor;  // a repeated key: the later value wins, as in Python
  }
  return tensors;
}

}  // namespace riw::riwnet::detail
