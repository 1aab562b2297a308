// Virtual KITTI 2 instanceSegmentation PNGs (indexed 8-bit, read with libpng).
#include <riw/datasets/vkitti2.hpp>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return riw::fuzz::readAsFile(data, size, ".png", [](const std::string& p) { riw::vkitti2::readInstancePng(p); });
}
