// SIGINT / SIGTERM during long commands: what was computed stays in .partial files, exit 130.
#include <nlohmann/json.hpp>

#include <csignal>
#include <filesystem>
#include <sstream>

#include "test_support.hpp"

namespace riw {
namespace {

namespace fs = std::filesystem;
using test::runCli;
using test::runCliAndSignal;

size_t lineCount(const std::string& path) {
  std::istringstream in(test::readFile(path));
  size_t n = 0;
  for (std::string line; std::getline(in, line);) n += line.empty() ? 0 : 1;
  return n;
}

TEST(CliInterrupt, SynthKeepsTheFinishedFramesInPartialFiles) {
  test::TempDir tmp;
  const std::string seq = tmp.path() + "/sequences/00";
  const auto r = runCliAndSignal("synth --out " + tmp.path() + " --frames 400 --seed 3 --scenario urban",
                                 [&](const std::string&) { return fs::exists(seq + "/image_2/000002.png"); }, SIGINT);
  ASSERT_EQ(r.exit_code, 130) << r.err;
  EXPECT_NE(r.err.find("interrupted: synth: stopped by signal 2"), std::string::npos) << r.err;
  // Neither times.txt nor the pose file: a stopped sequence must not look complete.
  EXPECT_FALSE(fs::exists(seq + "/times.txt"));
  EXPECT_FALSE(fs::exists(tmp.path() + "/poses/00.txt"));
  const size_t done = lineCount(seq + "/times.txt.partial");
  EXPECT_GE(done, 3u);
  EXPECT_LT(done, 400u);
  EXPECT_EQ(lineCount(tmp.path() + "/poses/00.txt.partial"), done);
  for (size_t i = 0; i < done; ++i) {  // every frame listed is there
    char name[16];
    std::snprintf(name, sizeof(name), "%06zu", i);
    EXPECT_TRUE(fs::exists(seq + "/velodyne/" + name + ".bin")) << name;
    EXPECT_TRUE(fs::exists(seq + "/image_2/" + name + ".png")) << name;
  }

  // A full run over the same folder replaces the partial files by the complete ones.
  const auto again = runCli("synth --out " + tmp.path() + " --frames 4 --seed 3 --scenario urban --quiet");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(lineCount(seq + "/times.txt"), 4u);
  EXPECT_FALSE(fs::exists(seq + "/times.txt.partial"));
  EXPECT_FALSE(fs::exists(tmp.path() + "/poses/00.txt.partial"));
}

TEST(CliInterrupt, SynthDatasetListsTheFinishedScenes) {
  test::TempDir tmp;
  const auto r = runCliAndSignal("synth-dataset --out " + tmp.path() + " --scenes 3 --frames 4 --seed 5",
                                 [&](const std::string&) { return fs::exists(tmp.path() + "/dataset.json.partial"); },
                                 SIGTERM);
  ASSERT_EQ(r.exit_code, 130) << r.err;
  EXPECT_NE(r.err.find("interrupted: synth-dataset: stopped by signal 15"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp.path() + "/dataset.json"));
  const auto partial = nlohmann::json::parse(test::readFile(tmp.path() + "/dataset.json.partial"));
  ASSERT_EQ(partial["scenes"].size(), 1u) << partial.dump();  // the finished first scene
  EXPECT_EQ(partial["scenes"][0]["sequence"], "00");
  EXPECT_TRUE(fs::exists(tmp.path() + "/sequences/00/times.txt"));
  EXPECT_TRUE(fs::exists(tmp.path() + "/sequences/01/times.txt.partial"));
}

TEST(CliInterrupt, RunAndCompareKeepThePosesSoFar) {
  test::TempDir tmp;
  ASSERT_EQ(runCli("synth --out " + tmp.path() + " --frames 60 --seed 11 --scenario jam --quiet").exit_code, 0);
  const std::string seq = tmp.path() + "/sequences/00";
  // The signal goes once the first frames are processed (the progress line counts them).
  auto afterFrames = [](const std::string& err) { return err.find("/60 (") != std::string::npos; };
  const std::string out = tmp.file("poses.txt");
  const auto r = runCliAndSignal("run --sequence " + seq + " --out " + out, afterFrames, SIGINT);
  ASSERT_EQ(r.exit_code, 130) << r.err;
  EXPECT_NE(r.err.find("interrupted: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("poses so far kept in " + out + ".partial"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  const size_t done = lineCount(out + ".partial");
  EXPECT_GE(done, 1u);
  EXPECT_LT(done, 60u);

  const std::string cmp = tmp.path() + "/cmp";
  const auto c = runCliAndSignal("compare --sequence " + seq + " --segmenters none,oracle --out " + cmp, afterFrames,
                                 SIGTERM);
  ASSERT_EQ(c.exit_code, 130) << c.err;
  EXPECT_TRUE(fs::exists(cmp + "/none/poses.txt.partial"));
  EXPECT_FALSE(fs::exists(cmp + "/none/poses.txt"));
  EXPECT_FALSE(fs::exists(cmp + "/oracle"));  // compare stopped with the first segmenter
  EXPECT_FALSE(fs::exists(cmp + "/compare.json"));
}

}  // namespace
}  // namespace riw
