// State dicts: files written by LibTorch (saveStateDict / torch::pickle_save) and by Python's
// torch.save(model.state_dict()) (an archive rebuilt here byte for byte as CPython's pickler writes
// it), and loading them into modules by name.
#include <riw/core/error.hpp>
#include <riw/riwnet/state_dict.hpp>

#include <caffe2/serialize/inline_container.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <functional>
#include <string>

#include "test_support.hpp"

namespace riw::riwnet {
namespace {

/// A conv "conv" (1 -> 2, 1x1) and a BN "bn" (2 channels): names conv.weight, conv.bias, bn.*.
struct TinyNetImpl : torch::nn::Module {
  TinyNetImpl()
      : conv(register_module("conv", torch::nn::Conv2d(torch::nn::Conv2dOptions(1, 2, 1)))),
        bn(register_module("bn", torch::nn::BatchNorm2d(2))) {}
  torch::nn::Conv2d conv;
  torch::nn::BatchNorm2d bn;
};
TORCH_MODULE(TinyNet);

std::string expectError(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no riw::Error thrown";
  return "";
}

// ---- Python's format, as CPython's pickler (protocol 2) writes torch.save(state_dict) ----

struct PickleBytes {
  std::string bytes;
  PickleBytes& op(unsigned char c) { bytes += static_cast<char>(c); return *this; }
  PickleBytes& u8(int v) { return op(static_cast<unsigned char>(v)); }
  PickleBytes& str(const std::string& s) {  // BINUNICODE
    op('X');
    for (int i = 0; i < 4; ++i) u8((s.size() >> (8 * i)) & 0xff);
    bytes += s;
    return *this;
  }
  PickleBytes& global(const std::string& module, const std::string& name) {
    op('c');
    bytes += module + "\n" + name + "\n";
    return *this;
  }
  PickleBytes& put(int id) { return op('q').u8(id); }  // BINPUT
  PickleBytes& get(int id) { return op('h').u8(id); }  // BINGET
  PickleBytes& int1(int v) { return op('K').u8(v); }   // BININT1
};

/// The pickle of
///   sd = OrderedDict(conv.weight = storage0[0:2] as [2,1,1,1], conv.bias = storage0[2:4],
///                    bn.num_batches_tracked = storage1 as a scalar)
///   sd._metadata = OrderedDict('' = {version: 1}, conv = {version: 1}, bn = {version: 2})
/// with the opcodes and memo numbering CPython 3 emits (see Lib/pickle.py save_reduce and
/// _batch_setitems; torch.serialization persistent_id; Tensor.__reduce_ex__).
std::string pythonStateDictPickle() {
  PickleBytes p;
  p.op(0x80).u8(2);                                                              // PROTO 2
  p.global("collections", "OrderedDict").put(0).op(')').op('R').put(1).op('(');  // sd = OrderedDict(); MARK
  // conv.weight: _rebuild_tensor_v2(storage, 0, (2,1,1,1), (1,1,1,1), False, OrderedDict())
  p.str("conv.weight").put(2).global("torch._utils", "_rebuild_tensor_v2").put(3).op('(');
  p.op('(').str("storage").put(4).global("torch", "FloatStorage").put(5).str("0").put(6).str("cpu").put(7).int1(4);
  p.op('t').put(8).op('Q');                                                // persistent id -> BINPERSID
  p.int1(0).op('(').int1(2).int1(1).int1(1).int1(1).op('t').put(9);          // offset, size
  p.op('(').int1(1).int1(1).int1(1).int1(1).op('t').put(10).op(0x89);        // stride, requires_grad
  p.get(0).op(')').op('R').put(11).op('t').put(12).op('R').put(13);          // hooks; rebuild
  // conv.bias: the same storage (memo hits for 'storage', FloatStorage, '0', 'cpu'), offset 2
  p.str("conv.bias").put(14).get(3).op('(');
  p.op('(').get(4).get(5).get(6).get(7).int1(4).op('t').put(15).op('Q');
  p.int1(2).int1(2).op(0x85).put(16).int1(1).op(0x85).put(17).op(0x89);     // offset 2, (2,), (1,)
  p.get(0).op(')').op('R').put(18).op('t').put(19).op('R').put(20);
  // bn.num_batches_tracked: a LongStorage of one element, size () and stride ()
  p.str("bn.num_batches_tracked").put(21).get(3).op('(');
  p.op('(').get(4).global("torch", "LongStorage").put(22).str("1").put(23).get(7).int1(1).op('t').put(24).op('Q');
  p.int1(0).op(')').op(')').op(0x89).get(0).op(')').op('R').put(25).op('t').put(26).op('R').put(27);
  p.op('u');  // SETITEMS
  // state {'_metadata': OrderedDict(...)} then BUILD
  p.op('}').put(28).str("_metadata").put(29).get(0).op(')').op('R').put(30).op('(');
  p.str("").put(31).op('}').put(32).str("version").put(33).int1(1).op('s');
  p.str("conv").put(34).op('}').put(35).get(33).int1(1).op('s');
  p.str("bn").put(36).op('}').put(37).get(33).int1(2).op('s');
  p.op('u').op('s').op('b').op('.');  // SETITEMS, SETITEM, BUILD, STOP
  return p.bytes;
}

/// A zip archive laid out as torch.save writes it: <name>/data.pkl, <name>/data/<key>, version.
void writeArchive(const std::string& path, const std::string& pickle,
                  const std::vector<std::pair<std::string, torch::Tensor>>& storages) {
  caffe2::serialize::PyTorchStreamWriter writer(path);
  writer.writeRecord("data.pkl", pickle.data(), pickle.size());
  writer.writeRecord("byteorder", "little", 6);
  for (const auto& [key, t] : storages) writer.writeRecord("data/" + key, t.data_ptr(), t.nbytes());
  writer.writeEndOfFile();
}

TEST(StateDict, ReadsPythonTorchSaveOfAnOrderedDict) {
  test::TempDir dir;
  const std::string path = dir.file("tiny.pth");
  writeArchive(path, pythonStateDictPickle(),
               {{"0", torch::tensor({1.5f, -2.0f, 0.25f, 4.0f})}, {"1", torch::tensor({int64_t{7}})}});
  const auto tensors = readStateDict(path);
  ASSERT_EQ(tensors.size(), 3u);
  const torch::Tensor& w = tensors.at("conv.weight");
  const torch::Tensor& b = tensors.at("conv.bias");
  const torch::Tensor& n = tensors.at("bn.num_batches_tracked");
  EXPECT_EQ(w.sizes(), (std::vector<int64_t>{2, 1, 1, 1}));
  EXPECT_TRUE(torch::equal(w.flatten(), torch::tensor({1.5f, -2.0f})));
  EXPECT_TRUE(torch::equal(b, torch::tensor({0.25f, 4.0f})));
  EXPECT_EQ(b.data_ptr<float>(), w.data_ptr<float>() + 2);  // one storage, read once, viewed twice
  EXPECT_EQ(n.scalar_type(), torch::kLong);
  EXPECT_EQ(n.dim(), 0);
  EXPECT_EQ(n.item<int64_t>(), 7);

  TinyNet net;
  const LoadReport report = loadStateDict(*net, tensors, path);
  EXPECT_EQ(report.loaded, (std::vector<std::string>{"conv.weight", "conv.bias", "bn.num_batches_tracked"}));
  EXPECT_EQ(report.missing, (std::vector<std::string>{"bn.weight", "bn.bias", "bn.running_mean", "bn.running_var"}));
  EXPECT_TRUE(report.unexpected.empty());
  EXPECT_TRUE(torch::equal(net->conv->bias, torch::tensor({0.25f, 4.0f})));
  EXPECT_EQ(net->bn->num_batches_tracked.item<int64_t>(), 7);
}

/// {'t': a float tensor over storage '0' (4 elements) with the given offset and size; the
/// integers as LONG1 (little-endian two's complement), as pickles write ints beyond 32 bits.
std::string long1Pickle(const std::string& offset_bytes, const std::string& size_bytes) {
  auto long1 = [](const std::string& b) { return std::string("\x8a", 1) + static_cast<char>(b.size()) + b; };
  PickleBytes p;
  p.op(0x80).u8(2).op('}').str("t").global("torch._utils", "_rebuild_tensor_v2").op('(');
  p.op('(').str("storage").global("torch", "FloatStorage").str("0").str("cpu");
  p.bytes += long1(std::string("\x04\0\0\0\0\0\0\0", 8));  // numel 4 in eight bytes
  p.op('t').op('Q');
  p.bytes += long1(offset_bytes);
  p.bytes += long1(size_bytes);
  p.op(0x85).int1(1).op(0x85).op(0x89).op('t').op('R').op('s').op('.');
  return p.bytes;
}

TEST(StateDict, Long1IntegersDecodeWithSign) {
  test::TempDir dir;
  const torch::Tensor storage = torch::tensor({1.0f, 2.0f, 3.0f, 4.0f});
  const std::string good = dir.file("good.pt");
  writeArchive(good, long1Pickle(std::string("\x01\x00", 2), std::string("\x03", 1)), {{"0", storage}});
  EXPECT_TRUE(torch::equal(readStateDict(good).at("t"), torch::tensor({2.0f, 3.0f, 4.0f})));
  const std::string negative = dir.file("negative.pt");  // offset 0xff = -1
  writeArchive(negative, long1Pickle(std::string("\xff", 1), std::string("\x01", 1)), {{"0", storage}});
  EXPECT_EQ(expectError([&] { readStateDict(negative); }), negative + ": malformed tensor (view outside its storage)");
}

TEST(StateDict, SaveStateDictRoundTripsThroughLibTorchsPickler) {
  test::TempDir dir;
  TinyNet a, b;
  {
    torch::NoGradGuard no_grad;
    a->bn->running_mean.uniform_();
    a->bn->num_batches_tracked.fill_(3);
  }
  saveStateDict(*a, dir.file("a.pt"));
  const auto tensors = readStateDict(dir.file("a.pt"));
  ASSERT_EQ(tensors.size(), 7u);  // conv weight/bias, bn weight/bias/running_mean/running_var/num_batches_tracked
  EXPECT_EQ(tensors.at("bn.num_batches_tracked").scalar_type(), torch::kLong);
  const LoadReport report = loadStateDict(*b, tensors, dir.file("a.pt"));
  EXPECT_EQ(report.loaded.size(), 7u);
  EXPECT_TRUE(report.missing.empty());
  EXPECT_TRUE(report.unexpected.empty());
  EXPECT_TRUE(torch::equal(a->conv->weight, b->conv->weight));
  EXPECT_TRUE(torch::equal(a->bn->running_mean, b->bn->running_mean));
  EXPECT_EQ(b->bn->num_batches_tracked.item<int64_t>(), 3);
}

TEST(StateDict, PrefixIsStrippedAndTheRestIsUnexpected) {
  TinyNet net;
  const std::map<std::string, torch::Tensor> tensors = {
      {"backbone.conv.weight", torch::full({2, 1, 1, 1}, 2.0, torch::kFloat64)},  // converted to float
      {"backbone.fc.weight", torch::zeros({3})},
      {"head.x", torch::zeros({1})},
      {"conv.bias", torch::zeros({2})}};  // no prefix: unexpected, not loaded
  const LoadReport report = loadStateDict(*net, tensors, "ckpt.pt", "backbone.");
  EXPECT_EQ(report.loaded, (std::vector<std::string>{"conv.weight"}));
  EXPECT_EQ(report.unexpected, (std::vector<std::string>{"backbone.fc.weight", "conv.bias", "head.x"}));
  EXPECT_EQ(report.missing.size(), 6u);
  EXPECT_EQ(net->conv->weight.scalar_type(), torch::kFloat32);
  EXPECT_TRUE(torch::equal(net->conv->weight, torch::full({2, 1, 1, 1}, 2.0f)));
}

TEST(StateDict, ShapeMismatchNamesTensorAndShapesAndCopiesNothing) {
  TinyNet net;
  const torch::Tensor weight_before = net->conv->weight.clone();
  const std::map<std::string, torch::Tensor> tensors = {{"conv.weight", torch::ones({2, 1, 1, 1})},
                                                        {"bn.running_var", torch::ones({4})}};
  EXPECT_EQ(expectError([&] { loadStateDict(*net, tensors, "/tmp/w.pt"); }),
            "/tmp/w.pt: tensor 'bn.running_var': expected [2], found [4]");
  EXPECT_TRUE(torch::equal(net->conv->weight, weight_before));
}

TEST(StateDict, ShapeStringFormatsLikePython) {
  EXPECT_EQ(shapeString({32, 32, 3, 3}), "[32, 32, 3, 3]");
  EXPECT_EQ(shapeString({}), "[]");
}

TEST(StateDict, FilesThatAreNotTensorDictsNameTheFile) {
  test::TempDir dir;
  const std::string missing = dir.file("absent.pt");
  EXPECT_EQ(expectError([&] { readStateDict(missing); }), missing + ": no such file");

  const std::string text = dir.file("text.pt");
  test::writeFile(text, "hello, not a zip");
  const std::string e1 = expectError([&] { readStateDict(text); });
  EXPECT_EQ(e1.rfind(text + ": not a PyTorch archive", 0), 0u) << e1;
  EXPECT_EQ(e1.find('\n'), std::string::npos) << e1;

  const std::string ints = dir.file("ints.pt");
  c10::Dict<std::string, int64_t> int_dict;
  int_dict.insert("epoch", 3);
  const std::vector<char> int_bytes = torch::pickle_save(int_dict);
  test::writeFile(ints, std::string(int_bytes.begin(), int_bytes.end()));
  EXPECT_EQ(expectError([&] { readStateDict(ints); }), ints + ": not a dict of tensors ('epoch' is a int)");

  const std::string tuple = dir.file("tuple.pt");
  const std::vector<char> tuple_bytes = torch::pickle_save(c10::ivalue::Tuple::create({torch::zeros({1})}));
  test::writeFile(tuple, std::string(tuple_bytes.begin(), tuple_bytes.end()));
  EXPECT_EQ(expectError([&] { readStateDict(tuple); }), tuple + ": not a dict of tensors (the file holds a tuple)");

  const std::string truncated = dir.file("truncated.pt");
  writeArchive(truncated, std::string("\x80\x02}", 3), {});
  EXPECT_EQ(expectError([&] { readStateDict(truncated); }), truncated + ": truncated pickle");

  const std::string short_storage = dir.file("short.pt");  // the pickle promises 4 floats, the record has 2
  writeArchive(short_storage, pythonStateDictPickle(), {{"0", torch::zeros({2})}, {"1", torch::zeros({1}, torch::kLong)}});
  EXPECT_EQ(expectError([&] { readStateDict(short_storage); }),
            short_storage + ": storage '0' holds 8 bytes, expected 16");
}

}  // namespace
}  // namespace riw::riwnet
