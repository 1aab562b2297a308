#pragma once
// Virtual KITTI 2 file names: DIR/PREFIX + frame as 5 digits + EXT (rgb_00042.jpg), shared by
// the reader and the writer.
#include <cstdio>
#include <string>

namespace riw::vkitti2 {

inline std::string indexedPath(const std::string& dir, const char* prefix, size_t frame, const char* ext) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%s%05zu%s", prefix, frame, ext);
  return dir + "/" + buf;
}

}  // namespace riw::vkitti2
