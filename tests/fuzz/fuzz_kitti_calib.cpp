// KITTI calib.txt (P0-P3, Tr; invertibility checked).
#include <riw/core/camera.hpp>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return riw::fuzz::readAsFile(data, size, ".txt", [](const std::string& p) { riw::KittiCalibration::load(p); });
}
