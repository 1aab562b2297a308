// The DV-LOAM pipeline's time per frame in visual-lidar mode with OctoMap fusion on 2 cores:
// frames are loaded into memory first (decoding is timed apart: `riwslam run` reads one frame
// ahead in a loader thread), then Pipeline::process runs on every frame and finish() drains
// segmentation and fusion. Reports the wall time per frame (fusion included), frames/s, the
// process CPU time per frame (all threads: what the run costs on a loaded machine too), the
// slowest frame, which keyframes got masks, and the per-stage breakdown of the main thread and of
// the background workers, with the load average before and after (other processes slow it).
//   ./build/apps/riwslam synth --out /tmp/bench/urban --frames 400 --seed 21 --scenario urban --moving 0
//   RIW_PIPELINE_SEQUENCE=/tmp/bench/urban/sequences/00 [RIW_PIPELINE_FRAMES=400]
//   [RIW_PIPELINE_SEGMENTER=none|oracle|riwnet|torchscript] [RIW_PIPELINE_SEGMENTER_OPTIONS=model=net.pt,threads=1]
//   [RIW_PIPELINE_IMAGES=image_2_fog] [RIW_PIPELINE_CONFIG=run.yaml] [RIW_PIPELINE_POSES=poses.txt]
//   [RIW_PIPELINE_RATE_HZ=10] [RIW_PIPELINE_SEGMENTER_DELAY_MS=250] ./build/tests/bench_pipeline
// RIW_PIPELINE_RATE_HZ plays the frames back in real time (frame i no earlier than i / rate s
// after the start, as a sensor delivers them) and reports how late frames were processed: the
// pipeline keeps up when no frame finishes more than a frame period late (frames_per_s counts the
// whole run, finish() included; stream_frames_per_s the frames alone). Without it frames
// follow each other at once (the pipeline's capacity; a slow segmenter then gets fewer frames of
// time per keyframe than in real time, so fewer keyframes get masks). LibTorch segmenters run one
// forward pass before the clock starts (their first one allocates and is ~5x slower).
// RIW_PIPELINE_SEGMENTER_DELAY_MS makes the segmenter answer that much later (sleeping, no CPU):
// the oracle then stands for a good network of that latency, to compare segmentation policies.
// RIW_PIPELINE_POSES writes the run's KITTI poses, for `riwslam eval` of this very run (with a
// slow segmenter, which keyframes get masks depends on the machine's load).
// riwnet and torchscript exist when the build has LibTorch.
#include <riw/core/config.hpp>
#include <riw/core/error.hpp>
#include <riw/core/timing.hpp>
#include <riw/datasets/kitti_io.hpp>
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/segmentation/motion_segmenter.hpp>
#include <riw/slam/pipeline/pipeline.hpp>
#ifdef RIW_HAVE_RIWNET
#include <riw/riwnet/torchscript_segmenter.hpp>  // registerSegmenters
#endif

#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

using namespace riw;

std::string env(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v && *v ? v : fallback;
}

/// "key=value,key=value" -> options (as --segmenter-option, comma separated).
SegmenterOptions parseOptions(const std::string& text) {
  SegmenterOptions options;
  std::stringstream items(text);
  for (std::string item; std::getline(items, item, ',');) {
    if (item.empty()) continue;
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0)
      throw Error("RIW_PIPELINE_SEGMENTER_OPTIONS: expected KEY=VALUE, got '" + item + "'");
    options[item.substr(0, eq)] = item.substr(eq + 1);
  }
  return options;
}

/// Answers `delay_ms` after the wrapped segmenter (which keeps its name: the oracle stays one).
class DelayedSegmenter final : public MotionSegmenter {
 public:
  DelayedSegmenter(std::unique_ptr<MotionSegmenter> inner, double delay_ms) : inner_(std::move(inner)), delay_ms_(delay_ms) {}
  std::string name() const override { return inner_->name(); }
  InstanceMasks segment(const cv::Mat& a, const cv::Mat& b, const SegmentationContext& ctx) override {
    std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(delay_ms_));
    return inner_->segment(a, b, ctx);
  }

 private:
  std::unique_ptr<MotionSegmenter> inner_;
  double delay_ms_;
};

/// The registry of `riwslam run`; LibTorch segmenters beside the pipeline get half the cores
/// (SegmenterRegistry::createBesidePipeline).
std::unique_ptr<MotionSegmenter> makeSegmenter(const std::string& name, SegmenterOptions options) {
  SegmenterRegistry registry = SegmenterRegistry::withBuiltins();
#ifdef RIW_HAVE_RIWNET
  riwnet::registerSegmenters(registry);
#endif
  return registry.createBesidePipeline(name, std::move(options));
}

/// User + system CPU time of the whole process (every thread), ms.
double processCpuMs() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  auto ms = [](const timeval& t) { return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_usec) * 1e-3; };
  return ms(u.ru_utime) + ms(u.ru_stime);
}

/// CPU time of the calling thread, ms: the main thread's own work (tracking, LiDAR mapping, ...)
/// without its waits, close to its wall time on idle cores.
double threadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

double loadAverage() {
  double load[1] = {0};
  return getloadavg(load, 1) == 1 ? load[0] : -1.0;
}

void printStages(const char* title, const StageTimings& t, double frames) {
  std::printf("%s (ms per call, max / ms per frame):\n", title);
  for (const std::string& stage : t.stages()) {
    const SampleStats s = t.stats(stage);
    std::printf("  %-21s %8.2f %8.1f  x %4zu  = %7.2f per frame\n", stage.c_str(), s.mean, s.max, s.count,
                s.total / frames);
  }
}

void BM_PipelineVisualLidarWithFusion(benchmark::State& state) {
  const std::string dir = env("RIW_PIPELINE_SEQUENCE", "");
  if (dir.empty()) {
    state.SkipWithError("set RIW_PIPELINE_SEQUENCE to a sequence directory (see the header comment)");
    return;
  }
  const KittiSequence seq = KittiSequence::open(dir);
  const size_t n = std::min<size_t>(std::stoul(env("RIW_PIPELINE_FRAMES", "400")), seq.size());
  const std::string segmenter = env("RIW_PIPELINE_SEGMENTER", "none");
  const SegmenterOptions options = parseOptions(env("RIW_PIPELINE_SEGMENTER_OPTIONS", ""));
  FrameContent content;
  content.image = true;
  content.image_variant = env("RIW_PIPELINE_IMAGES", "image_2");
  content.moving_mask = segmenter == "oracle" && seq.hasMovingMasks();
  std::vector<Frame> frames;
  StageTimings load;
  for (size_t i = 0; i < n; ++i) {
    Stopwatch w;
    frames.push_back(seq.load(i, content));
    load.add("load", w.elapsedMs());
  }
  slam::PipelineConfig config;
  if (const std::string yaml = env("RIW_PIPELINE_CONFIG", ""); !yaml.empty()) {  // as `riwslam run --config`
    ConfigReader reader = ConfigReader::fromFile(yaml);
    config = slam::PipelineConfig::fromConfig(reader);
    reader.finish();
  }
  for (auto _ : state) {
    // Created (model loaded, warmed up) before the clock starts.
    std::unique_ptr<MotionSegmenter> seg = makeSegmenter(segmenter, options);
    if (segmenter == "riwnet" || segmenter == "torchscript") seg->segment(frames[0].image, frames[1 % n].image, {});
    if (const double delay = std::stod(env("RIW_PIPELINE_SEGMENTER_DELAY_MS", "0")); delay > 0)
      seg = std::make_unique<DelayedSegmenter>(std::move(seg), delay);
    slam::Pipeline pipeline(config, seq.calibration(), seq.imageSize(), std::move(seg));
    const double rate_hz = std::stod(env("RIW_PIPELINE_RATE_HZ", "0"));
    double max_late_ms = 0;
    size_t late_frames = 0;
    const double load_before = loadAverage();
    const double cpu_before = processCpuMs(), main_before = threadCpuMs();
    Stopwatch wall;
    for (size_t i = 0; i < n; ++i) {
      slam::PipelineFrame f;
      f.index = i;
      f.scan = frames[i].scan;
      f.image = frames[i].image;
      f.gt_moving_mask = frames[i].moving_mask;
      if (rate_hz > 0) {
        const double due_ms = 1000.0 * static_cast<double>(i) / rate_hz;  // the frame arrives
        if (wall.elapsedMs() < due_ms)
          std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(due_ms - wall.elapsedMs()));
      }
      pipeline.process(std::move(f));
      if (rate_hz > 0) {  // done before the next frame arrives?
        const double late_ms = wall.elapsedMs() - 1000.0 * static_cast<double>(i + 1) / rate_hz;
        max_late_ms = std::max(max_late_ms, late_ms);
        late_frames += late_ms > 0;
      }
    }
    const double stream_ms = wall.elapsedMs();  // the last frame processed; finish() flushes after it
    pipeline.finish();
    const double ms = wall.elapsedMs();
    const double cpu_ms = processCpuMs() - cpu_before, main_cpu_ms = threadCpuMs() - main_before;
    const double per_frame = ms / static_cast<double>(n);
    if (const std::string out = env("RIW_PIPELINE_POSES", ""); !out.empty()) kitti::writePoses(out, pipeline.posesCam0());
    size_t segmented = 0, skipped = 0, late = 0, early = 0;
    std::string segmented_frames;
    for (const slam::KeyframeReport& k : pipeline.keyframeReports()) {
      skipped += k.segmentation_skipped;
      late += k.masks_late;
      early += k.tracked_before_masks;
      if (k.segmented) {
        ++segmented;
        if (segmented <= 12) segmented_frames += " " + std::to_string(k.frame);
      }
    }
    const SampleStats frame_ms = pipeline.timings().stats("frame_total");
    state.counters["ms_per_frame"] = per_frame;
    state.counters["frames_per_s"] = 1000.0 / per_frame;
    // The rate frames are taken at while they stream in, without the end-of-run flush (the last
    // segmentation, the fusion of the last keyframes).
    state.counters["stream_frames_per_s"] = 1000.0 * static_cast<double>(n) / stream_ms;
    state.counters["cpu_ms_per_frame"] = cpu_ms / static_cast<double>(n);
    state.counters["main_cpu_ms_per_frame"] = main_cpu_ms / static_cast<double>(n);
    state.counters["max_frame_ms"] = frame_ms.max;
    state.counters["keyframes"] = static_cast<double>(pipeline.keyframeReports().size());
    state.counters["segmented"] = static_cast<double>(segmented);
    state.counters["fused_scans"] = pipeline.fusion() ? static_cast<double>(pipeline.fusion()->numScans()) : 0.0;
    if (rate_hz > 0) {
      state.counters["late_frames"] = static_cast<double>(late_frames);
      std::printf("real time at %.1f Hz: %zu of %zu frames done after the next one arrived, at most %.1f ms late\n",
                  rate_hz, late_frames, n, std::max(0.0, max_late_ms));
    }
    std::printf("segmenter %s, policy %s: %zu frames, %zu keyframes (%zu with masks:%s%s; %zu skipped, %zu late, "
                "%zu tracked against before their masks)\n",
                segmenter.c_str(), slam::segmentationPolicyName(config.segmentation_policy).c_str(), n,
                pipeline.keyframeReports().size(), segmented, segmented_frames.c_str(), segmented > 12 ? " ..." : "",
                skipped, late, early);
    std::printf("%.1f ms per frame wall (%.1f frames/s, fusion drained), CPU per frame %.1f ms (all threads), "
                "%.1f ms (main thread), slowest frame %.1f ms, %.1f ms per frame decoding apart; "
                "load average %.2f -> %.2f\n",
                per_frame, 1000.0 / per_frame, cpu_ms / static_cast<double>(n), main_cpu_ms / static_cast<double>(n),
                frame_ms.max, load.stats("load").mean, load_before, loadAverage());
    printStages("main thread", pipeline.timings(), static_cast<double>(n));
    printStages("background", pipeline.backgroundTimings(), static_cast<double>(n));
    StageTimings lidar;  // LiDAR mapping's own stages on the keyframes
    for (const slam::KeyframeReport& k : pipeline.keyframeReports())
      for (const auto& [stage, ms] : k.lidar.timings_ms) lidar.add(stage, ms);
    printStages("lidar mapping on keyframes", lidar, static_cast<double>(n));
  }
}
BENCHMARK(BM_PipelineVisualLidarWithFusion)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
