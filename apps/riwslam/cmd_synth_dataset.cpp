// riwslam synth-dataset: the synthetic motion-segmentation dataset, the project's equivalent of
// the paper's VKITTI-moving: K scenes of the three scenarios (urban, highway, jam), every
// weather variant of every frame, train/test split lists and the paper's subsets Fog, Rain and
// Illumination (sunset + morning + overcast).
//
// On-disk layout (DIR = --out) — a KITTI odometry root with one sequence per scene, so every
// scene opens with KittiSequence / `riwslam run`:
//   DIR/sequences/SS/image_2/NNNNNN.png            clear camera image (1241x376, KITTI 00 P2)
//   DIR/sequences/SS/image_2_<variant>/NNNNNN.png  variant = fog, rain, sunset, morning, overcast
//                                                  (same geometry and motion, only appearance)
//   DIR/sequences/SS/moving_masks_2/NNNNNN.png     16-bit id of the moving instance at each
//                                                  pixel (0 = static); valid for every variant
//   DIR/sequences/SS/velodyne/NNNNNN.bin,
//   DIR/sequences/SS/labels/NNNNNN.label           only with --with-lidar (clear-weather LiDAR)
//   DIR/sequences/SS/calib.txt, times.txt, scene.json
//   DIR/poses/SS.txt                               camera-0 ground truth (KITTI convention)
//   DIR/splits/train.txt, DIR/splits/test.txt      one "SS NNNNNN" line per frame; the two are
//                                                  disjoint and together list every frame
//   DIR/subsets/<subset>_train.txt, _test.txt      one "SS NNNNNN variant" line per image:
//        clear        -> clear
//        fog          -> fog
//        rain         -> rain
//        illumination -> sunset, morning, overcast
//        all          -> every variant
//   DIR/dataset.json                               seed, scenes (scenario, seed, frames, split),
//                                                  variants, subsets, counts; written last (a
//                                                  run that stops early leaves dataset.json.partial
//                                                  listing the finished scenes; SIGINT/SIGTERM
//                                                  stop it so, exit 130, the scene in progress
//                                                  with times.txt.partial and poses .partial)
// Variants: fog from the clear render's radiance and range; rain, sunset, morning, overcast
// re-rendered with their own light (low sun -> long cast shadows) then post-processed, see
// riw/datasets/weather/synth_weather.hpp; config "weather: {rerender: false}" relights instead.
// Scene SS = 00, 01, ... has scenario urban / highway / jam for SS mod 3 = 0 / 1 / 2 and the
// generator seed S * 1000 + SS (reproducible alone with `riwslam synth --seed`).
// Split: in every scene the first frames are train and the last round(N * test_fraction) are
// test — contiguous blocks keep the consecutive frame pairs that motion segmentation feeds on
// together, and every scenario appears in both splits. Defaults: 7 scenes x 133 frames = 931
// frames per variant, 658 train + 273 test (the paper: 930 = 660 + 270).
#include <riw/core/atomic_file.hpp>
#include <riw/core/config.hpp>
#include <riw/core/error.hpp>
#include <riw/core/interrupt.hpp>
#include <riw/core/log.hpp>
#include <riw/core/progress.hpp>
#include <riw/datasets/kitti_io.hpp>
#include <riw/datasets/synth/generator.hpp>
#include <riw/datasets/synth/sequence_writer.hpp>
#include <riw/datasets/weather/synth_weather.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>

#include "commands.hpp"

namespace riw::app {

namespace {

struct SynthDatasetOptions {
  std::string out;
  int scenes = 7;
  int frames = 133;
  uint64_t seed = 1;
  double test_fraction = 270.0 / 930.0;
  bool with_lidar = false;
  bool quiet = false;
  std::string config;
};

struct SceneSpec {
  std::string sequence;
  synth::Scenario scenario;
  uint64_t seed;
  size_t frames, train_frames;
};

/// A subset of the image variants (paper: Fog, Rain, Illumination).
struct Subset {
  std::string name;
  std::vector<weather::Weather> variants;
};

std::vector<Subset> subsets() {
  using weather::Weather;
  return {{"clear", {Weather::kClear}},
          {"fog", {Weather::kFog}},
          {"rain", {Weather::kRain}},
          {"illumination", {Weather::kSunset, Weather::kMorning, Weather::kOvercast}},
          {"all", weather::allWeathers()}};
}

std::string sequenceName(int k) {
  const std::string s = std::to_string(k);
  return s.size() < 2 ? "0" + s : s;
}

std::vector<SceneSpec> planScenes(const SynthDatasetOptions& o) {
  const synth::Scenario scenarios[3] = {synth::Scenario::kUrban, synth::Scenario::kHighway, synth::Scenario::kJam};
  const auto n = static_cast<size_t>(o.frames);
  const auto test = static_cast<size_t>(std::lround(static_cast<double>(n) * o.test_fraction));
  const size_t test_frames = std::clamp<size_t>(test, 1, n - 1);  // both splits non-empty
  std::vector<SceneSpec> specs;
  for (int k = 0; k < o.scenes; ++k)
    specs.push_back({sequenceName(k), scenarios[k % 3], o.seed * 1000 + static_cast<uint64_t>(k), n, n - test_frames});
  return specs;
}

void writeLines(const std::string& path, const std::vector<std::string>& lines) {
  writeFileAtomic(path, [&](std::ostream& os) {
    for (const std::string& l : lines) os << l << '\n';
  });
}

/// splits/{train,test}.txt and subsets/<subset>_{train,test}.txt.
void writeSplits(const std::string& dir, const std::vector<SceneSpec>& scenes) {
  for (const bool train : {true, false}) {
    const std::string split = train ? "train" : "test";
    std::vector<std::string> frames;
    for (const SceneSpec& s : scenes) {
      const size_t begin = train ? 0 : s.train_frames, end = train ? s.train_frames : s.frames;
      for (size_t i = begin; i < end; ++i) frames.push_back(s.sequence + " " + kitti::frameName(i));
    }
    writeLines(dir + "/splits/" + split + ".txt", frames);
    for (const Subset& sub : subsets()) {
      std::vector<std::string> lines;
      for (const std::string& f : frames)
        for (weather::Weather w : sub.variants) lines.push_back(f + " " + weather::weatherName(w));
      writeLines(dir + "/subsets/" + sub.name + "_" + split + ".txt", lines);
    }
  }
}

nlohmann::json datasetJson(const SynthDatasetOptions& o, const std::vector<SceneSpec>& scenes, size_t done) {
  nlohmann::json j;
  j["format"] = "riwslam synth-dataset 1";
  j["seed"] = o.seed;
  j["with_lidar"] = o.with_lidar;
  j["test_fraction"] = o.test_fraction;
  j["variants"] = nlohmann::json::array();
  for (weather::Weather w : weather::allWeathers())
    j["variants"].push_back({{"name", weather::weatherName(w)}, {"folder", weather::imageFolder(w)}});
  j["subsets"] = nlohmann::json::object();
  for (const Subset& s : subsets()) {
    nlohmann::json v = nlohmann::json::array();
    for (weather::Weather w : s.variants) v.push_back(weather::weatherName(w));
    j["subsets"][s.name] = v;
  }
  size_t train = 0, test = 0;
  j["scenes"] = nlohmann::json::array();
  for (size_t k = 0; k < done; ++k) {
    const SceneSpec& s = scenes[k];
    j["scenes"].push_back({{"sequence", s.sequence},
                           {"scenario", synth::scenarioName(s.scenario)},
                           {"seed", s.seed},
                           {"frames", s.frames},
                           {"train_frames", {0, s.train_frames}},
                           {"test_frames", {s.train_frames, s.frames}}});
    train += s.train_frames;
    test += s.frames - s.train_frames;
  }
  j["counts"] = {{"scenes", done}, {"train_frames", train}, {"test_frames", test},
                 {"images_per_variant", train + test}};
  return j;
}

void writeJson(const std::string& path, const nlohmann::json& j) {
  const std::string text = j.dump(1) + "\n";
  writeBytesAtomic(path, text.data(), text.size());
}

int runSynthDataset(const SynthDatasetOptions& o) {
  if (o.out.empty()) throw Error("synth-dataset: --out is required");
  ConfigReader config = o.config.empty() ? ConfigReader() : ConfigReader::fromFile(o.config);
  synth::ScenarioConfig base;
  ConfigReader scene_section = config.section("scene");
  base.read(scene_section);
  const weather::WeatherConfig weather_config = weather::readWeatherConfig(config.section("weather"));
  config.finish();

  ensureDirectory(o.out);
  ensureDirectory(o.out + "/splits");
  ensureDirectory(o.out + "/subsets");
  const std::vector<SceneSpec> scenes = planScenes(o);

  synth::SequenceOptions seq;
  seq.out_dir = o.out;
  seq.write_lidar = o.with_lidar;
  seq.write_images = true;
  seq.progress = !o.quiet;
  for (weather::Weather w : weather::allWeathers())
    if (w != weather::Weather::kClear) seq.weather.push_back(weather::weatherName(w));
  const synth::WeatherHooks hooks = weather::makeWeatherHooks(weather_config, seq.camera);

  const std::string partial = o.out + "/dataset.json.partial";
  InterruptGuard interrupt;
  seq.stop_requested = [&interrupt] { return interrupt.interrupted(); };
  Progress progress("synth-dataset", static_cast<size_t>(o.scenes) * static_cast<size_t>(o.frames), !o.quiet);
  for (size_t k = 0; k < scenes.size(); ++k) {
    const SceneSpec& s = scenes[k];
    synth::ScenarioConfig sc = base;
    sc.scenario = s.scenario;
    sc.seed = s.seed;
    sc.frames = s.frames;
    spdlog::info("synth-dataset: scene {} ({}, seed {}), {} frames x {} variants", s.sequence,
                 synth::scenarioName(s.scenario), s.seed, s.frames, seq.weather.size() + 1);
    const synth::Scene scene = synth::generateScene(sc);
    seq.sequence = s.sequence;
    seq.camera.noise_seed = s.seed;
    if (synth::writeSequence(scene, seq, hooks) < scene.frames) {
      progress.done();
      throw Interrupted("synth-dataset: stopped by signal " + std::to_string(interrupt.signal()) + " in scene " +
                        s.sequence + "; finished scenes in " + partial + ", scene " + s.sequence +
                        "'s frames so far in times.txt.partial and poses/" + s.sequence + ".txt.partial");
    }
    writeJson(partial, datasetJson(o, scenes, k + 1));
    progress.tick(s.frames);
  }
  progress.done();
  writeSplits(o.out, scenes);
  writeJson(o.out + "/dataset.json", datasetJson(o, scenes, scenes.size()));
  std::error_code ec;
  std::filesystem::remove(partial, ec);
  const nlohmann::json counts = datasetJson(o, scenes, scenes.size())["counts"];
  std::printf("synth-dataset: %d scenes, %zu frames per variant (%zu train, %zu test), 6 variants -> %s\n",
              o.scenes, counts["images_per_variant"].get<size_t>(), counts["train_frames"].get<size_t>(),
              counts["test_frames"].get<size_t>(), o.out.c_str());
  return 0;
}

}  // namespace

Command addSynthDatasetCommand(CLI::App& root) {
  auto opt = std::make_shared<SynthDatasetOptions>();
  Command c;
  c.cli = root.add_subcommand("synth-dataset",
                              "Generate the synthetic motion-segmentation dataset (scenes x weather variants, "
                              "train/test splits, Fog/Rain/Illumination subsets)");
  c.cli->add_option("--out", opt->out, "Output directory (a KITTI odometry root)")->required();
  c.cli->add_option("--scenes", opt->scenes, "Number of scenes (scenarios urban, highway, jam in turn)")
      ->check(CLI::Range(1, 99))
      ->capture_default_str();
  c.cli->add_option("--frames", opt->frames, "Frames per scene")->check(CLI::Range(2, 100000))->capture_default_str();
  c.cli->add_option("--seed", opt->seed, "Dataset seed (scene k uses seed*1000 + k)")->capture_default_str();
  c.cli->add_option("--test-fraction", opt->test_fraction, "Share of each scene's frames (the last ones) in test")
      ->check(CLI::Range(0.01, 0.99))
      ->capture_default_str();
  c.cli->add_flag("--with-lidar", opt->with_lidar, "Also write velodyne/ and labels/ (clear weather)");
  c.cli->add_flag("--quiet", opt->quiet, "No progress lines");
  c.cli->add_option("--config", opt->config, "YAML config: sections 'scene' (generator; scenario, seed and frames are set per scene) and "
                    "'weather' (fog, rain, sunset, morning, overcast, lidar; 'rerender: false' relights the clear "
                    "render instead of re-rendering: faster, no new cast shadows)");
  c.run = [opt] { return runSynthDataset(*opt); };
  return c;
}

}  // namespace riw::app
