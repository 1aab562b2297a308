// KITTI times.txt.
#include <riw/datasets/kitti_io.hpp>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return riw::fuzz::readAsFile(data, size, ".txt", [](const std::string& p) { riw::kitti::readTimes(p); });
}
