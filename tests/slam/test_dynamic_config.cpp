// The dynamic-filter, fusion, export and map-eval configs load from YAML through ConfigReader.
#include <riw/core/config.hpp>
#include <riw/core/error.hpp>
#include <riw/slam/dynamic/dynamic_filter.hpp>
#include <riw/slam/map/map_evaluation.hpp>
#include <riw/slam/map/map_exporter.hpp>
#include <riw/slam/map/map_fusion.hpp>
#include <riw/slam/pipeline/pipeline.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace riw::slam {
namespace {

TEST(MapConfigs, ReadFromYamlSections) {
  ConfigReader root = ConfigReader::fromString(
      "dynamic_filter:\n  lidar_dilation_px: 4\n  cluster_mask_fraction: 0.6\n  ground:\n    cell_size: 0.5\n"
      "map_fusion:\n  resolution: 0.25\n  prob_miss: 0.4\n  free_margin: 0.5\n  ground:\n    max_ground_z: -1.2\n"
      "map_export:\n  ply: false\n  top_view:\n    up_axis: z\n"
      "map_eval:\n  voxel: 0.1\n",
      "test.yaml");
  DynamicFilterConfig filter;
  MapFusionConfig fusion;
  MapExportConfig exporter;
  MapEvalConfig eval;
  ConfigReader f = root.section("dynamic_filter"), m = root.section("map_fusion"), x = root.section("map_export"),
               e = root.section("map_eval");
  filter.read(f);
  fusion.read(m);
  exporter.read(x);
  eval.read(e);
  EXPECT_NO_THROW(root.finish());
  EXPECT_EQ(filter.lidar_dilation_px, 4);
  EXPECT_DOUBLE_EQ(filter.cluster_mask_fraction, 0.6);
  EXPECT_DOUBLE_EQ(filter.ground.cell_size, 0.5);
  EXPECT_EQ(filter.visual_dilation_px, DynamicFilterConfig{}.visual_dilation_px);  // default kept
  EXPECT_DOUBLE_EQ(fusion.resolution, 0.25);
  EXPECT_DOUBLE_EQ(fusion.prob_miss, 0.4);
  EXPECT_DOUBLE_EQ(fusion.free_margin, 0.5);
  EXPECT_DOUBLE_EQ(fusion.ground.max_ground_z, -1.2);
  EXPECT_FALSE(exporter.ply);
  EXPECT_EQ(exporter.view.up_axis, "z");
  EXPECT_DOUBLE_EQ(eval.voxel, 0.1);
}

TEST(MapConfigs, UnknownKeysAndOutOfRangeValuesNameTheFile) {
  ConfigReader root = ConfigReader::fromString("map_fusion:\n  resolutoin: 0.2\n", "bad.yaml");
  MapFusionConfig fusion;
  ConfigReader m = root.section("map_fusion");
  fusion.read(m);
  try {
    root.finish();
    FAIL() << "unknown key accepted";
  } catch (const Error& err) {
    EXPECT_THAT(err.what(), ::testing::HasSubstr("bad.yaml:2"));
    EXPECT_THAT(err.what(), ::testing::HasSubstr("map_fusion.resolutoin"));
  }
  ConfigReader range = ConfigReader::fromString("cluster_mask_fraction: 1.5\n", "r.yaml");
  DynamicFilterConfig filter;
  EXPECT_THROW(filter.read(range), Error);
}

TEST(PipelineConfigs, ChoicesCheckedAfterReadingNameTheFileAndLine) {
  // fuzz_pipeline_config's first find: "loss:" with no value read as 'null' and failed with
  // "registration.loss must be ..." and no file; rings.mode, alignment.max_iterations and the
  // top view's up_axis were checked the same way.
  auto errorFor = [](const std::string& yaml) {
    try {
      ConfigReader reader = ConfigReader::fromString(yaml, "run.yaml");
      PipelineConfig::fromConfig(reader);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  using ::testing::HasSubstr;
  EXPECT_THAT(errorFor("mode: lidar\nlidar:\n  registration:\n    loss:\n"), HasSubstr("run.yaml:"));
  EXPECT_THAT(errorFor("mode: lidar\nlidar:\n  registration:\n    loss:\n"), HasSubstr("'lidar.registration.loss' = 'null'"));
  EXPECT_THAT(errorFor("lidar:\n  registration:\n    loss: l2\n"), HasSubstr("huber"));
  EXPECT_THAT(errorFor("lidar:\n  rings:\n    mode: spiral\n"), HasSubstr("run.yaml:3"));
  EXPECT_THAT(errorFor("visual:\n  alignment:\n    max_iterations: []\n"), HasSubstr("run.yaml:"));
  EXPECT_THAT(errorFor("visual:\n  alignment:\n    max_iterations: [5, 2000]\n"), HasSubstr("run.yaml:3"));
  EXPECT_EQ(errorFor("lidar:\n  registration:\n    loss: cauchy\n"), "");
  ConfigReader view = ConfigReader::fromString("top_view:\n  up_axis: w\n", "export.yaml");
  MapExportConfig exporter;
  try {
    exporter.read(view);
    FAIL() << "up_axis w accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("export.yaml"));
  }
}

}  // namespace
}  // namespace riw::slam
