// YAML configs: the pipeline's (every section: lidar, visual, keyframes, dynamic, fusion), read
// as `riwslam run --config` reads them, unknown keys included.
#include <riw/core/config.hpp>
#include <riw/slam/pipeline/pipeline.hpp>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return riw::fuzz::readAsFile(data, size, ".yaml", [](const std::string& p) {
    riw::ConfigReader reader = riw::ConfigReader::fromFile(p);
    riw::slam::PipelineConfig::fromConfig(reader);
    reader.finish();
  });
}
