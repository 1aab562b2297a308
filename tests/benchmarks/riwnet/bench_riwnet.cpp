// RiWNet speed on this machine: inference of a frame pair (with and without reusing frame t+1's
// features), one training step of 2 pairs, and every module on its own. Random weights of the
// configured shape: speed does not depend on the values, except that random weights score no
// cell above the threshold, so the inference benchmarks run the kernel branch nowhere (the best
// case); BM_CandidateHead/1 gives the head's cost with candidates on every cell (the worst case).
//   ./build/tests/bench_riwnet                      default model (R18 x0.5, riwfpn C64, light head)
//   RIW_RIWNET_CONFIG=my.yaml ./build/tests/bench_riwnet
//   RIW_RIWNET_THREADS=1 ...                         threads (default: all cores)
// Peak memory (max RSS) is reported as a counter of the training step.
#include <riw/riwnet/model_io.hpp>
#include <riw/riwnet/runtime.hpp>

#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <cstdlib>
#include <memory>

namespace riw::riwnet {
namespace {

RiWNetConfig benchConfig() {
  const char* path = std::getenv("RIW_RIWNET_CONFIG");
  return path && *path ? RiWNetConfig::fromFile(path) : RiWNetConfig();
}

struct Fixture {
  RiWNet model{benchConfig()};
  torch::Tensor rgb_t, rgb_t1;  // KITTI-sized frames, resized inside like real input
  Fixture() {
    const char* threads = std::getenv("RIW_RIWNET_THREADS");
    configureRuntime(threads ? std::atoi(threads) : 0);
    torch::manual_seed(0);
    rgb_t = torch::rand({1, 3, 375, 1242});
    rgb_t1 = torch::rand({1, 3, 375, 1242});
    model->eval();
  }
};

Fixture& fixture() {
  static Fixture f;  // built once for all benchmarks of the run
  return f;
}

double maxRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

void BM_InferencePair(benchmark::State& state) {
  auto& f = fixture();
  for (auto _ : state) benchmark::DoNotOptimize(f.model->predict(f.rgb_t, f.rgb_t1).scores);
}

void BM_InferenceReusingFeatures(benchmark::State& state) {
  auto& f = fixture();
  FrameFeatures cache;
  f.model->predict(f.rgb_t, f.rgb_t1, &cache);
  for (auto _ : state) benchmark::DoNotOptimize(f.model->predict(f.rgb_t1, f.rgb_t, &cache).scores);
}

/// Ground truth: two car-like boxes per image at the padded input size.
std::vector<GroundTruth> boxes(const RiWNetConfig& c, int64_t batch) {
  std::vector<GroundTruth> gt;
  for (int64_t b = 0; b < batch; ++b) {
    GroundTruth g;
    g.masks = torch::zeros({2, c.input.paddedHeight(), c.input.paddedWidth()}, torch::kUInt8);
    g.masks[0].narrow(0, 80, 40).narrow(1, 100 + 50 * b, 90).fill_(1);
    g.masks[1].narrow(0, 100, 60).narrow(1, 400, 120).fill_(1);
    g.labels = torch::zeros({2}, torch::kInt64);
    gt.push_back(g);
  }
  return gt;
}

void BM_TrainingStep2Pairs(benchmark::State& state) {
  auto& f = fixture();
  f.model->train();
  torch::optim::SGD sgd(f.model->parameters(), torch::optim::SGDOptions(1e-3).momentum(0.9).weight_decay(1e-5));
  const RiWNetConfig& c = f.model->config();
  const torch::Tensor t = f.model->prepare(torch::rand({2, 3, c.input.height, c.input.width}));
  const torch::Tensor t1 = f.model->prepare(torch::rand({2, 3, c.input.height, c.input.width}));
  const auto gt = boxes(c, 2);
  for (auto _ : state) {
    sgd.zero_grad();
    LossTerms loss = f.model->loss(t, t1, gt);
    loss.total.backward();
    sgd.step();
  }
  f.model->eval();
  state.counters["peak_rss_MB"] = maxRssMb();
}

// ---- modules, frame t only (eval mode, no grad) ----
struct Stages {
  torch::Tensor prepared, prepared_t1;
  std::vector<torch::Tensor> c;
  FrameFeatures p, p1, fused;
  HeadOutput head;
};

Stages& stages() {
  static Stages s = [] {
    auto& f = fixture();
    torch::NoGradGuard no_grad;
    Stages st;
    st.prepared = f.model->prepare(f.rgb_t);
    st.prepared_t1 = f.model->prepare(f.rgb_t1);
    st.c = f.model->backbone->forward(st.prepared);
    st.p = f.model->neck->forward(st.c);
    st.p1 = f.model->features(st.prepared_t1);
    st.fused = f.model->config().temporal.enabled ? f.model->fuseTemporal(st.p, st.p1) : st.p;
    st.head = f.model->head(st.fused);
    return st;
  }();
  return s;
}

void BM_Backbone(benchmark::State& state) {
  torch::NoGradGuard no_grad;
  for (auto _ : state) benchmark::DoNotOptimize(fixture().model->backbone->forward(stages().prepared));
}

void BM_Neck(benchmark::State& state) {
  torch::NoGradGuard no_grad;
  for (auto _ : state) benchmark::DoNotOptimize(fixture().model->neck->forward(stages().c));
}

/// The two PTI blocks on tensors of their real shapes (C5 -> C4, C4 -> C3).
void BM_PatchMatching(benchmark::State& state) {
  torch::NoGradGuard no_grad;
  const auto modules = fixture().model->neck->named_modules("", false);
  const std::string name = "pti." + std::to_string(state.range(0));
  if (!modules.contains(name)) {
    state.SkipWithError("no PTI block in this neck");
    return;
  }
  auto* block = modules[name]->as<CrossScalePatchMatching>();
  const auto& p = stages().p;  // P3 (index 1), P4 (2), P5 (3) have the channels and sizes of the block's inputs
  const torch::Tensor fine = state.range(0) == 0 ? p[2] : p[1], coarse = state.range(0) == 0 ? p[3] : p[2];
  for (auto _ : state) benchmark::DoNotOptimize(block->forward(fine, coarse));
}

void BM_ConvLSTM(benchmark::State& state) {
  torch::NoGradGuard no_grad;
  if (!fixture().model->config().temporal.enabled) {
    state.SkipWithError("temporal off");
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(fixture().model->fuseTemporal(stages().p, stages().p1));
}

void BM_Head(benchmark::State& state) {
  torch::NoGradGuard no_grad;
  for (auto _ : state) benchmark::DoNotOptimize(fixture().model->head(stages().fused).mask_features);
}

/// The inference head: Arg 0 = no candidate cell (random weights: the category branch only),
/// Arg 1 = every cell a candidate (kernel branch and mask features on all levels, worst case).
void BM_CandidateHead(benchmark::State& state) {
  torch::NoGradGuard no_grad;
  RiWNetImpl& model = *fixture().model;
  const InferenceConfig saved = model.config().inference;
  InferenceConfig inference = saved;
  if (state.range(0) == 1) inference.score_threshold = 0.0;
  model.setInference(inference);
  for (auto _ : state) benchmark::DoNotOptimize(model.candidateHead(stages().fused).mask_features);
  model.setInference(saved);
}

void BM_PostProcessing(benchmark::State& state) {
  torch::NoGradGuard no_grad;
  const RiWNetConfig& c = fixture().model->config();
  // Random weights score nothing: lower the threshold so post-processing works on 500 candidates.
  InferenceConfig inference = c.inference;
  inference.score_threshold = 0.0;
  const SoloPostprocessor post(c.head, inference);
  for (auto _ : state) {
    const Instances inst = post.run(stages().head, 0);
    benchmark::DoNotOptimize(fixture().model->finish(inst, 375, 1242).masks);
  }
}

BENCHMARK(BM_InferencePair)->Unit(benchmark::kMillisecond)->MinTime(3.0);
BENCHMARK(BM_InferenceReusingFeatures)->Unit(benchmark::kMillisecond)->MinTime(3.0);
BENCHMARK(BM_TrainingStep2Pairs)->Unit(benchmark::kMillisecond)->MinTime(5.0);
BENCHMARK(BM_Backbone)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Neck)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PatchMatching)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ConvLSTM)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Head)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CandidateHead)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PostProcessing)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace riw::riwnet

BENCHMARK_MAIN();
