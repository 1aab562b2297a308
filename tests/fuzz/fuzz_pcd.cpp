// PCD (header validation, then PCL's decoder for ascii, binary and binary_compressed).
#include <riw/slam/map/point_file_io.hpp>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return riw::fuzz::readAsFile(data, size, ".pcd", [](const std::string& p) { riw::slam::readPcd(p); });
}
