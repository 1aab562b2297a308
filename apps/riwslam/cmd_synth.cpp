// riwslam synth: generate a synthetic KITTI-format sequence (world, LiDAR, camera, ground
// truth, optional weather variants). Same seed and options -> the same bytes.
#include <riw/core/atomic_file.hpp>
#include <riw/core/config.hpp>
#include <riw/core/error.hpp>
#include <riw/core/interrupt.hpp>
#include <riw/core/timing.hpp>
#include <riw/datasets/synth/generator.hpp>
#include <riw/datasets/synth/sequence_writer.hpp>
#include <riw/datasets/synth/vkitti2_export.hpp>
#include <riw/datasets/weather/synth_weather.hpp>

#include <cstdio>
#include <string>

#include "commands.hpp"

namespace riw::app {
namespace {

struct SynthArgs {
  std::string out, sequence = "00", scenario = "urban", weather, config, vkitti2_out;
  long long frames = 0;
  unsigned long long seed = 1;
  int moving = -1, parked = -1, threads = 0;
  double speed = -1;
  bool lidar_weather = false, quiet = false;
};

/// Reads the optional YAML config: sections scene, lidar, camera, weather.
void readConfigFile(const std::string& path, synth::ScenarioConfig& scene, synth::SequenceOptions& seq,
                    weather::WeatherConfig& wcfg) {
  ConfigReader root = ConfigReader::fromFile(path);
  ConfigReader sc = root.section("scene");
  scene.read(sc);
  ConfigReader lidar = root.section("lidar");
  seq.lidar.read(lidar);
  ConfigReader cam = root.section("camera");
  cam.get("noise_sigma", seq.camera.noise.gaussian_sigma, 0.0f, 100.0f)
      .get("shot_noise", seq.camera.noise.shot_noise, 0.0f, 10.0f)
      .get("gamma", seq.camera.noise.gamma, 0.5f, 5.0f)
      .get("shadows", seq.shadows);
  wcfg = weather::readWeatherConfig(root.section("weather"));
  root.finish();
}

int runSynth(const SynthArgs& a, CLI::App* cli) {
  synth::ScenarioConfig scene;
  synth::SequenceOptions seq;
  weather::WeatherConfig wcfg;
  if (!a.config.empty()) readConfigFile(a.config, scene, seq, wcfg);
  if (cli->count("--frames") || a.config.empty()) {
    if (a.frames <= 0) throw Error("--frames must be a positive number of frames (got " + std::to_string(a.frames) + ")");
    scene.frames = static_cast<size_t>(a.frames);
  }
  if (cli->count("--seed")) scene.seed = a.seed;
  if (cli->count("--scenario")) scene.scenario = synth::parseScenario(a.scenario);
  if (cli->count("--moving")) scene.moving = a.moving;
  if (cli->count("--parked")) scene.parked = a.parked;
  if (cli->count("--speed")) {
    if (!(a.speed >= 0.5 && a.speed <= 40.0)) throw Error("--speed must be in [0.5, 40] m/s");
    scene.ego_speed = a.speed;
  }
  for (const weather::Weather w : weather::parseWeatherList(a.weather))
    if (w != weather::Weather::kClear) seq.weather.push_back(weather::weatherName(w));
  seq.out_dir = a.out;
  seq.sequence = a.sequence;
  seq.lidar_weather = a.lidar_weather;
  seq.progress = !a.quiet;
  seq.threads = a.threads;
  seq.camera.noise_seed = scene.seed;
  seq.lidar.noise_seed = scene.seed ^ 0x5EEDull;

  if (!a.vkitti2_out.empty()) ensureDirectory(a.vkitti2_out);  // fail before the long run
  Stopwatch watch;
  const synth::Scene world = synth::generateScene(scene);
  size_t moving = 0, parked = 0;
  for (const auto& o : world.objects) {
    moving += o.moving ? 1 : 0;
    parked += (!o.moving && o.instance_id != 0) ? 1 : 0;
  }
  const synth::WeatherHooks hooks = weather::makeWeatherHooks(wcfg, seq.camera);
  InterruptGuard interrupt;
  seq.stop_requested = [&interrupt] { return interrupt.interrupted(); };
  const size_t n = synth::writeSequence(world, seq, hooks);
  if (n < world.frames)
    throw Interrupted("synth: stopped by signal " + std::to_string(interrupt.signal()) + " after " + std::to_string(n) +
                      " of " + std::to_string(world.frames) + " frames; their times and poses in " + a.out +
                      "/sequences/" + a.sequence + "/times.txt.partial and " + a.out + "/poses/" + a.sequence +
                      ".txt.partial");
  std::printf("synth: %zu frames of '%s' (seed %llu, %zu moving, %zu parked cars%s%s) -> %s/sequences/%s in %.1f s\n", n,
              world.scenario.c_str(), static_cast<unsigned long long>(world.seed), moving, parked,
              seq.weather.empty() ? "" : ", weather: ", a.weather.c_str(), a.out.c_str(), a.sequence.c_str(),
              watch.elapsedSeconds());
  if (!a.vkitti2_out.empty()) {  // the same frames again in the Virtual KITTI 2 layout
    Stopwatch vk_watch;
    synth::Vkitti2ExportOptions vk;
    vk.out_dir = a.vkitti2_out;
    vk.scene_name = synth::vkitti2SceneName(a.sequence);
    vk.render = seq;
    synth::writeVkitti2Scene(world, vk, hooks);
    std::printf("synth: Virtual KITTI 2 layout -> %s/%s in %.1f s\n", a.vkitti2_out.c_str(), vk.scene_name.c_str(),
                vk_watch.elapsedSeconds());
  }
  return 0;
}

}  // namespace

Command addSynthCommand(CLI::App& root) {
  auto args = std::make_shared<SynthArgs>();
  Command c;
  c.cli = root.add_subcommand("synth", "Generate a synthetic KITTI-format sequence with moving cars and ground truth");
  CLI::App* s = c.cli;
  s->add_option("--out", args->out, "Output dataset root (DIR/sequences/XX, DIR/poses/XX.txt)")->required();
  s->add_option("--sequence", args->sequence, "Sequence name XX")->capture_default_str();
  s->add_option("--frames", args->frames, "Number of frames (10 Hz)");
  s->add_option("--seed", args->seed, "Random seed")->capture_default_str();
  s->add_option("--scenario", args->scenario, "urban | highway | jam")
      ->check(CLI::IsMember({"urban", "highway", "jam"}))
      ->capture_default_str();
  s->add_option("--moving", args->moving, "Moving cars (default: scenario's)")->check(CLI::Range(0, 500));
  s->add_option("--parked", args->parked, "Parked cars (default: scenario's)")->check(CLI::Range(0, 2000));
  s->add_option("--speed", args->speed, "Ego cruise speed in m/s (default: urban 10, highway 22, jam 5)");
  s->add_option("--weather", args->weather, "Extra camera variants: comma list of clear,fog,rain,sunset,morning,overcast");
  s->add_flag("--lidar-weather", args->lidar_weather, "Degrade the LiDAR in fog/rain (the first of them in --weather)");
  s->add_option("--config", args->config, "YAML config (sections scene, lidar, camera, weather)");
  s->add_option("--threads", args->threads, "Worker threads (0 = all cores; output is identical)")->check(CLI::Range(0, 256));
  s->add_option("--vkitti2-out", args->vkitti2_out,
                 "Also write the frames in the Virtual KITTI 2 layout (DIR/SceneXX/{clone,<weather>})");
  s->add_flag("--quiet", args->quiet, "No progress line");
  c.run = [args, s] { return runSynth(*args, s); };
  return c;
}

}  // namespace riw::app
