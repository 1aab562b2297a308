// The DV-LOAM pipeline's time per frame in visual-lidar mode with OctoMap fusion on 2 cores:
// frames are loaded into memory first (decoding is timed apart: `riwslam run` reads one frame
// ahead in a loader thread), then Pipeline::process runs on every frame and finish() drains
// segmentation and fusion. Reports the wall time per frame (fusion included) and the per-stage
// breakdown of the main thread and of the background workers.
//   ./build/apps/riwslam synth --out /tmp/bench/urban --frames 400 --seed 21 --scenario urban --moving 0
//   RIW_PIPELINE_SEQUENCE=/tmp/bench/urban/sequences/00 [RIW_PIPELINE_FRAMES=400]
//   [RIW_PIPELINE_SEGMENTER=oracle] [RIW_PIPELINE_IMAGES=image_2_fog] [RIW_PIPELINE_CONFIG=run.yaml]
//   ./build/tests/bench_pipeline
#include <riw/core/config.hpp>
#include <riw/core/timing.hpp>
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/segmentation/oracle_segmenter.hpp>
#include <riw/slam/pipeline/pipeline.hpp>

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace {

using namespace riw;

std::string env(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v && *v ? v : fallback;
}

void printStages(const char* title, const StageTimings& t, double frames) {
  std::printf("%s (ms per call / ms per frame):\n", title);
  for (const std::string& stage : t.stages()) {
    const SampleStats s = t.stats(stage);
    std::printf("  %-20s %8.2f  x %4zu  = %7.2f per frame\n", stage.c_str(), s.mean, s.count, s.total / frames);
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
    slam::Pipeline pipeline(config, seq.calibration(), seq.imageSize(),
                            segmenter == "oracle" ? std::make_unique<OracleSegmenter>() : nullptr);
    Stopwatch wall;
    for (size_t i = 0; i < n; ++i) {
      slam::PipelineFrame f;
      f.index = i;
      f.scan = frames[i].scan;
      f.image = frames[i].image;
      f.gt_moving_mask = frames[i].moving_mask;
      pipeline.process(std::move(f));
    }
    pipeline.finish();
    const double ms = wall.elapsedMs();
    const double per_frame = ms / static_cast<double>(n);
    state.counters["ms_per_frame"] = per_frame;
    state.counters["keyframes"] = static_cast<double>(pipeline.keyframeReports().size());
    state.counters["fused_scans"] = pipeline.fusion() ? static_cast<double>(pipeline.fusion()->numScans()) : 0.0;
    std::printf("%zu frames, %zu keyframes: %.1f ms per frame wall (fusion drained), %.1f ms per frame decoding apart\n",
                n, pipeline.keyframeReports().size(), per_frame, load.stats("load").mean);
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
