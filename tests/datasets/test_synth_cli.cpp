// riwslam synth end to end: same seed and options -> the same bytes (also with 1 vs all
// threads), another seed -> other bytes, weather variants through the weather module, and
// clear errors for bad options.
#include <gtest/gtest.h>
#include <riw/core/error.hpp>
#include <riw/datasets/synth/generator.hpp>
#include <riw/datasets/synth/sequence_writer.hpp>

#include <filesystem>
#include <map>

#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using riw::test::readFile;
using riw::test::runCli;
using riw::test::TempDir;

/// Relative path -> content of every file under dir.
std::map<std::string, std::string> tree(const std::string& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = readFile(e.path().string());
  return out;
}

/// A small, fast configuration: reduced image and LiDAR resolution.
std::string smallConfig(const TempDir& dir) {
  const std::string path = dir.file("small.yaml");
  riw::test::writeFile(path, "scene:\n  image_width: 320\n  image_height: 100\nlidar:\n  azimuth_steps: 400\n");
  return path;
}

TEST(SynthCli, SameSeedSameBytesOtherSeedOtherBytes) {
  TempDir dir;
  const std::string cfg = smallConfig(dir);
  const std::string common = " --frames 3 --scenario jam --quiet --config " + cfg;
  const auto a = runCli("synth --out " + dir.file("a") + " --seed 4 --threads 1" + common);
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const auto b = runCli("synth --out " + dir.file("b") + " --seed 4" + common);
  ASSERT_EQ(b.exit_code, 0) << b.err;
  const auto c = runCli("synth --out " + dir.file("c") + " --seed 5" + common);
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const auto ta = tree(dir.file("a")), tb = tree(dir.file("b")), tc = tree(dir.file("c"));
  ASSERT_EQ(ta.size(), 3u * 4u + 4u);  // 4 files per frame + calib, times, scene.json, poses
  ASSERT_EQ(ta.size(), tb.size());
  for (const auto& [name, content] : ta) {
    ASSERT_TRUE(tb.count(name)) << name;
    EXPECT_TRUE(content == tb.at(name)) << name << " differs between 1 thread and all threads";
  }
  EXPECT_NE(ta.at("sequences/00/velodyne/000001.bin"), tc.at("sequences/00/velodyne/000001.bin"));
  EXPECT_NE(ta.at("sequences/00/image_2/000001.png"), tc.at("sequences/00/image_2/000001.png"));
  EXPECT_NE(a.out.find("3 frames of 'jam'"), std::string::npos) << a.out;
}

TEST(SynthCli, WritesWeatherVariants) {
  TempDir dir;
  const auto r = runCli("synth --out " + dir.path() + " --frames 1 --seed 2 --quiet --weather fog,overcast --config " +
                        smallConfig(dir));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string clear = readFile(dir.file("sequences/00/image_2/000000.png"));
  const std::string fog = readFile(dir.file("sequences/00/image_2_fog/000000.png"));
  const std::string overcast = readFile(dir.file("sequences/00/image_2_overcast/000000.png"));
  ASSERT_FALSE(fog.empty());
  ASSERT_FALSE(overcast.empty());
  EXPECT_NE(clear, fog);
  EXPECT_NE(clear, overcast);
}

TEST(SynthCli, RejectsBadOptions) {
  TempDir dir;
  auto r = runCli("synth --out " + dir.path() + " --frames -3");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("frames"), std::string::npos) << r.err;
  r = runCli("synth --out " + dir.path() + " --frames 0");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--frames must be a positive"), std::string::npos) << r.err;
  r = runCli("synth --out " + dir.path() + " --frames 2 --weather fog,snow");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("unknown weather 'snow'"), std::string::npos) << r.err;
  r = runCli("synth --out /proc/riwslam-synth-test --frames 1 --quiet");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("error:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("/proc/riwslam-synth-test"), std::string::npos) << r.err;
  r = runCli("synth --out " + dir.path() + " --frames 2 --scenario mars");
  EXPECT_EQ(r.exit_code, 2);
  r = runCli("synth --frames 2");
  EXPECT_EQ(r.exit_code, 2);
  r = runCli("synth --out " + dir.path() + " --frames 2 --speed 100");
  EXPECT_EQ(r.exit_code, 1);
  r = runCli("synth --out " + dir.path() + " --frames 2 --lidar-weather");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("lidar-weather"), std::string::npos) << r.err;
  riw::test::writeFile(dir.file("bad.yaml"), "scene:\n  frobnicate: 3\n");
  r = runCli("synth --out " + dir.path() + " --frames 2 --config " + dir.file("bad.yaml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("frobnicate"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir.file("sequences/00/velodyne/000000.bin")));
}

TEST(SynthGenerator, ScenariosHaveTheirTraffic) {
  for (const char* name : {"urban", "highway", "jam"}) {
    riw::synth::ScenarioConfig c;
    c.scenario = riw::synth::parseScenario(name);
    c.frames = 20;
    c.seed = 9;
    const riw::synth::Scene s = riw::synth::generateScene(c);
    size_t moving = 0, parked = 0, lead = 0, oncoming = 0;
    for (const auto& o : s.objects) {
      moving += o.moving;
      parked += !o.moving && o.instance_id != 0;
      lead += o.role == "lead";
      oncoming += o.role == "oncoming";
      if (o.moving) {
        EXPECT_EQ(o.semantic_class, riw::synth::cls::kMovingCar);
      }
    }
    EXPECT_EQ(lead, 1u) << name;
    EXPECT_GT(oncoming, 0u) << name;
    EXPECT_GE(moving, std::string(name) == "jam" ? 20u : 10u) << name;
    if (std::string(name) != "highway") {
      EXPECT_GT(parked, 5u) << name;
    }
    // Ego speed within the scenario's band over the sequence.
    for (size_t i = 1; i < s.frames; ++i) {
      const double v = (s.veloPose(i).translation() - s.veloPose(i - 1).translation()).norm() * s.frame_rate;
      EXPECT_LT(v, std::string(name) == "highway" ? 26.0 : 15.5) << name;
      EXPECT_GT(v, std::string(name) == "jam" ? 0.5 : 5.0) << name;
    }
  }
  EXPECT_THROW(riw::synth::parseScenario("mars"), riw::Error);
}

}  // namespace
