// PLY (header validation, then PCL's decoder).
#include <riw/slam/map/point_file_io.hpp>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return riw::fuzz::readAsFile(data, size, ".ply", [](const std::string& p) { riw::slam::readPly(p); });
}
