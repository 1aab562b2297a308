// Progress line and ETA, duration formatting, and per-stage timing statistics.
#include <riw/core/progress.hpp>
#include <riw/core/timing.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <thread>

namespace riw {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

TEST(Progress, FormatDuration) {
  EXPECT_EQ(formatDuration(0), "00:00");
  EXPECT_EQ(formatDuration(59.4), "00:59");
  EXPECT_EQ(formatDuration(61), "01:01");
  EXPECT_EQ(formatDuration(3599), "59:59");
  EXPECT_EQ(formatDuration(3661), "1:01:01");
  EXPECT_EQ(formatDuration(-1), "--:--");
  EXPECT_EQ(formatDuration(std::nan("")), "--:--");
}

TEST(Progress, EtaIsRemainingWorkOverRate) {
  Stopwatch outside;
  Progress p("synth", 40, /*enabled=*/false);
  EXPECT_LT(p.etaSeconds(), 0);  // unknown before the first tick
  EXPECT_THAT(p.line(), HasSubstr("ETA --:--"));
  p.tick(10);
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  const double eta = p.etaSeconds(), rate = p.rate();
  const double elapsed = outside.elapsedSeconds();
  // 10 of 40 done after t seconds: rate = 10 / t, ETA = 30 / rate = 3 t.
  EXPECT_NEAR(eta * rate, 30.0, 0.3);
  EXPECT_NEAR(eta, 3.0 * elapsed, 0.05 * elapsed + 0.005);
  EXPECT_THAT(p.line(), StartsWith("synth 10/40 (25%) "));
  EXPECT_THAT(p.line(), HasSubstr(" it/s ETA 00:00 elapsed 00:00"));
  p.tick(30);
  EXPECT_NEAR(p.etaSeconds(), 0.0, 1e-12);
  EXPECT_THAT(p.line(), StartsWith("synth 40/40 (100%) "));
}

int countLines(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  int lines = 0;
  for (int c; (c = std::fgetc(f)) != EOF;) lines += c == '\n';
  return lines;
}

TEST(Progress, PrintsLinesToNonTerminalsAndRespectsTheInterval) {
  std::FILE* every = std::tmpfile();
  {
    Progress p("a", 3, true, every, 0.0);
    for (int i = 0; i < 3; ++i) p.tick();
  }
  EXPECT_EQ(countLines(every), 3);  // one line per tick, no extra line at destruction
  std::fclose(every);

  std::FILE* rare = std::tmpfile();
  {
    Progress p("b", 5, true, rare, 1e9);
    for (int i = 0; i < 5; ++i) p.tick();
  }
  EXPECT_EQ(countLines(rare), 2);  // the first tick and the final one
  std::fclose(rare);

  std::FILE* quiet = std::tmpfile();
  {
    Progress p("c", 5, false, quiet, 0.0);
    for (int i = 0; i < 5; ++i) p.tick();
  }
  EXPECT_EQ(countLines(quiet), 0);
  std::fclose(quiet);
}

TEST(StageTimings, StatsPerStageInFirstSeenOrder) {
  StageTimings t;
  t.add("lidar", 1.0);
  t.add("visual", 10.0);
  t.add("lidar", 3.0);
  t.add("visual", 20.0);
  t.add("lidar", 2.0);
  EXPECT_EQ(t.stages(), (std::vector<std::string>{"lidar", "visual"}));
  const SampleStats l = t.stats("lidar");
  EXPECT_EQ(l.count, 3u);
  EXPECT_DOUBLE_EQ(l.mean, 2.0);
  EXPECT_DOUBLE_EQ(l.median, 2.0);
  EXPECT_DOUBLE_EQ(l.min, 1.0);
  EXPECT_DOUBLE_EQ(l.max, 3.0);
  EXPECT_DOUBLE_EQ(l.total, 6.0);
  EXPECT_DOUBLE_EQ(t.stats("visual").median, 15.0);  // even count: mean of the middle two
  EXPECT_EQ(t.stats("missing").count, 0u);
  const nlohmann::json j = t.toJson();
  EXPECT_DOUBLE_EQ(j["visual"]["mean_ms"].get<double>(), 15.0);
  EXPECT_DOUBLE_EQ(j["lidar"]["max_ms"].get<double>(), 3.0);
  EXPECT_EQ(j["lidar"]["count"].get<size_t>(), 3u);
}

TEST(StageTimings, ScopedStageRecordsItsDuration) {
  StageTimings t;
  {
    ScopedStage s(t, "sleep");
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_EQ(t.stats("sleep").count, 1u);
  EXPECT_GE(t.stats("sleep").mean, 19.0);
  EXPECT_LT(t.stats("sleep").mean, 2000.0);
}

}  // namespace
}  // namespace riw
