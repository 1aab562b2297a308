// ConfigReader: defaults survive, values are read, ranges are checked, unknown keys are reported
// with file:line and the full key.
#include <riw/core/config.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "test_support.hpp"

namespace riw {
namespace {

using ::testing::HasSubstr;

struct LidarConfig {
  int beams = 64;
  double range_m = 120.0;
  std::string name = "hdl64";
  bool noise = true;
};

struct Config {
  double voxel = 0.4;
  int iterations = 10;
  LidarConfig lidar;
};

Config read(ConfigReader r) {
  Config c;
  r.get("voxel", c.voxel, 0.01, 10.0).get("iterations", c.iterations, 1, 100);
  ConfigReader l = r.section("lidar");
  l.get("beams", c.lidar.beams, 1, 128).get("range_m", c.lidar.range_m).get("name", c.lidar.name).get("noise", c.lidar.noise);
  r.finish();
  return c;
}

std::string errorOf(const std::string& yaml) {
  try {
    read(ConfigReader::fromString(yaml, "run.yaml"));
  } catch (const Error& e) {
    return e.what();
  }
  return "<no error>";
}

TEST(ConfigReader, EmptyKeepsDefaults) {
  const Config c = read(ConfigReader::fromString("", "run.yaml"));
  EXPECT_DOUBLE_EQ(c.voxel, 0.4);
  EXPECT_EQ(c.iterations, 10);
  EXPECT_EQ(c.lidar.beams, 64);
  EXPECT_EQ(c.lidar.name, "hdl64");
  const Config d = read(ConfigReader());
  EXPECT_EQ(d.lidar.range_m, 120.0);
}

TEST(ConfigReader, ReadsPresentValuesAndKeepsOthers) {
  const Config c = read(ConfigReader::fromString("voxel: 0.25\nlidar:\n  beams: 32\n  name: vlp\n  noise: false\n", "run.yaml"));
  EXPECT_DOUBLE_EQ(c.voxel, 0.25);
  EXPECT_EQ(c.iterations, 10);  // absent: default kept
  EXPECT_EQ(c.lidar.beams, 32);
  EXPECT_EQ(c.lidar.name, "vlp");
  EXPECT_FALSE(c.lidar.noise);
  EXPECT_DOUBLE_EQ(c.lidar.range_m, 120.0);
}

TEST(ConfigReader, UnknownKeyNamesFileLineAndKey) {
  EXPECT_EQ(errorOf("voxel: 0.3\nvoxle: 0.2\n"), "run.yaml:2: unknown key 'voxle'");
  EXPECT_EQ(errorOf("voxel: 0.3\nlidar:\n  beams: 16\n  bemas: 3\n"), "run.yaml:4: unknown key 'lidar.bemas'");
  // fuzz_pipeline_config: a map as a key threw yaml-cpp's TypedBadConversion past every handler.
  EXPECT_EQ(errorOf("voxel: 0.3\n{beams: 2}: 1\n"), "run.yaml:2: a key must be a plain name, not a map or list");
  EXPECT_EQ(errorOf("{voxel: 0.3, [1, 2]: x}\n"), "run.yaml:1: a key must be a plain name, not a map or list");
}

TEST(ConfigReader, RangeAndTypeErrorsNameTheLine) {
  EXPECT_THAT(errorOf("iterations: 0\n"), HasSubstr("run.yaml:1: 'iterations' = 0 is out of range [1, 100]"));
  EXPECT_THAT(errorOf("lidar:\n  beams: 500\n"), HasSubstr("run.yaml:2: 'lidar.beams' = 500 is out of range"));
  EXPECT_THAT(errorOf("voxel: .nan\n"), HasSubstr("run.yaml:1: 'voxel'"));  // NaN must not pass a range check
  EXPECT_EQ(errorOf("iterations: many\n"), "run.yaml:1: bad value for 'iterations'");
  EXPECT_EQ(errorOf("voxel: 1\nlidar: 5\n"), "run.yaml:2: 'lidar' must be a mapping");
  EXPECT_THAT(errorOf("voxel: [1, 2\n"), HasSubstr("run.yaml:"));  // YAML syntax error
}

TEST(ConfigReader, FromFileNamesTheFile) {
  test::TempDir tmp;
  test::writeFile(tmp.file("c.yaml"), "iterations: 5\nextra: 1\n");
  try {
    read(ConfigReader::fromFile(tmp.file("c.yaml")));
    FAIL() << "unknown key accepted";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), tmp.file("c.yaml") + ":2: unknown key 'extra'");
  }
  EXPECT_THROW(ConfigReader::fromFile(tmp.file("missing.yaml")), Error);
  test::writeFile(tmp.file("list.yaml"), "- 1\n- 2\n");
  EXPECT_THROW(ConfigReader::fromFile(tmp.file("list.yaml")), Error);
}

}  // namespace
}  // namespace riw
