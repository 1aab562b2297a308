// KITTI poses/XX.txt (3x4 rows; rotations checked and re-orthonormalised).
#include <riw/datasets/kitti_io.hpp>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return riw::fuzz::readAsFile(data, size, ".txt", [](const std::string& p) { riw::kitti::readPoses(p); });
}
