// TorchScript export: the network is traced (preprocessing included, at the configured input
// size), the post-processing is the very TorchScript source SoloPostprocessor runs in C++.
#include <riw/core/atomic_file.hpp>
#include <riw/core/error.hpp>
#include <riw/riwnet/model_io.hpp>

#include <torch/csrc/jit/frontend/tracer.h>
#include <torch/script.h>

#include <cstdio>
#include <sstream>

namespace riw::riwnet {

namespace {

/// A float literal TorchScript reads as float (never as int).
std::string floatLiteral(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  std::string s = buf;
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

/// Parameters stop requiring gradients while the export runs: the tracer bakes them into the
/// graph as constants, and TorchScript only takes constants that need no gradient (also when
/// the graph is inlined into forward and saved).
class FrozenParameters {
 public:
  explicit FrozenParameters(RiWNetImpl& model) : model_(model), was_training_(model.is_training()) {
    for (auto& p : model.parameters()) {
      saved_.emplace_back(p, p.requires_grad());
      p.set_requires_grad(false);
    }
    model.eval();
  }
  ~FrozenParameters() {
    for (auto& [p, g] : saved_) p.set_requires_grad(g);
    model_.train(was_training_);
  }
  FrozenParameters(const FrozenParameters&) = delete;
  FrozenParameters& operator=(const FrozenParameters&) = delete;

 private:
  RiWNetImpl& model_;
  bool was_training_;
  std::vector<std::pair<torch::Tensor, bool>> saved_;
};

/// Traces preprocessing + network into a graph: (image_t, image_t1) -> (5 category maps,
/// 5 kernel maps, mask features).
std::shared_ptr<torch::jit::Graph> traceNetwork(RiWNetImpl& model, const torch::Tensor& a, const torch::Tensor& b) {
  auto fn = [&model](torch::jit::Stack inputs) -> torch::jit::Stack {
    const torch::Tensor t = model.prepare(inputs[0].toTensor());
    const torch::Tensor t1 = model.config().temporal.enabled ? model.prepare(inputs[1].toTensor()) : torch::Tensor();
    const RiWNetOutput out = model.forward(t, t1);
    std::vector<c10::IValue> flat;
    for (const auto& c : out.head.category) flat.emplace_back(c);
    for (const auto& k : out.head.kernels) flat.emplace_back(k);
    flat.emplace_back(out.head.mask_features);
    return {c10::ivalue::Tuple::create(std::move(flat))};
  };
  return torch::jit::tracer::trace({a, b}, fn, [](const torch::autograd::Variable&) { return std::string(); },
                                   /*strict=*/false, /*force_outplace=*/false)
      .first->graph;
}

std::string forwardSource(const RiWNetConfig& c) {
  std::ostringstream s;
  s << "def forward(self, image_t, image_t1):\n"
    << "    out = self.network(image_t, image_t1)\n"
    << "    category = [out[0], out[1], out[2], out[3], out[4]]\n"
    << "    kernels = [out[5], out[6], out[7], out[8], out[9]]\n"
    << "    masks, scores, labels = self.solo_postprocess(category, kernels, out[10], 0, [";
  for (size_t i = 0; i < c.head.strides.size(); ++i) s << (i ? ", " : "") << c.head.strides[i];
  s << "], " << floatLiteral(c.inference.score_threshold) << ", " << floatLiteral(c.inference.mask_threshold) << ", "
    << floatLiteral(c.inference.update_threshold) << ", " << floatLiteral(c.inference.nms_sigma) << ", "
    << c.inference.nms_pre << ", " << c.inference.max_instances << ")\n"
    << "    return masks[:, :" << c.input.height << ", :" << c.input.width << "], scores\n";
  return s.str();
}

}  // namespace

void exportTorchScript(RiWNetImpl& model, const std::string& path) {
  torch::NoGradGuard no_grad;
  const FrozenParameters frozen(model);
  const RiWNetConfig& c = model.config();
  // Not the input size, so the trace records the resize (which is the identity at that size).
  const torch::Tensor example = torch::full({1, 3, 2 * c.input.height, 2 * c.input.width}, 0.5);
  std::shared_ptr<torch::jit::Graph> graph = traceNetwork(model, example, example);

  torch::jit::Module exported("RiWNetTorchScript");
  graph->insertInput(0, "self")->setType(exported._ivalue()->type());
  auto network = exported._ivalue()->compilation_unit()->create_function(
      c10::QualifiedName(*exported.type()->name(), "network"), graph);
  exported.type()->addMethod(network);
  exported.define(SoloPostprocessor::torchScriptSource());
  exported.define(forwardSource(c));
  exported.register_attribute("riwnet_config", c10::StringType::get(), c.toYaml());

  writeFileAtomic(path, [&exported](std::ostream& out) { exported.save(out); }, /*binary=*/true);
}

}  // namespace riw::riwnet
