// KITTI velodyne/NNNNNN.bin and SemanticKITTI labels/NNNNNN.label (binary records).
#include <riw/datasets/kitti_io.hpp>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  riw::fuzz::readAsFile(data, size, ".bin", [](const std::string& p) { riw::kitti::readVelodyne(p); });
  // Labels with and without an expected count (the count of a scan of this size).
  return riw::fuzz::readAsFile(data, size, ".label", [size](const std::string& p) {
    riw::kitti::readLabels(p);
    riw::kitti::readLabels(p, size / 16 + 1);
  });
}
