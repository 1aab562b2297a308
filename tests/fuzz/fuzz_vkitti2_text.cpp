// Virtual KITTI 2 text files (bbox, pose, info, intrinsic, extrinsic), each reader on each input.
#include <riw/datasets/vkitti2.hpp>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using riw::fuzz::readAsFile;
  readAsFile(data, size, ".txt", [](const std::string& p) { riw::vkitti2::readBBoxes(p); });
  readAsFile(data, size, ".txt", [](const std::string& p) { riw::vkitti2::readObjectPoses(p); });
  readAsFile(data, size, ".txt", [](const std::string& p) { riw::vkitti2::readInfo(p); });
  readAsFile(data, size, ".txt", [](const std::string& p) { riw::vkitti2::readIntrinsics(p); });
  return readAsFile(data, size, ".txt", [](const std::string& p) { riw::vkitti2::readExtrinsics(p); });
}
