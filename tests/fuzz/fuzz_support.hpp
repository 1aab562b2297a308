#pragma once
// libFuzzer harness support: the readers take paths, so each input is written to a scratch file
// first. riw::Error is the expected answer to bad input; anything else (another exception, a
// sanitizer report, a crash) escapes and libFuzzer saves the input as a crash.
#include <riw/core/error.hpp>

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

namespace riw::fuzz {

/// Writes the input to <tmp>/riwfuzz_<pid><extension> (reused across inputs) and returns the path.
inline const std::string& scratchFile(const uint8_t* data, size_t size, const char* extension) {
  static const std::string path =
      (std::filesystem::temp_directory_path() / ("riwfuzz_" + std::to_string(::getpid()) + extension)).string();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();  // the harness itself is broken: stop at once
  if (size && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

/// Calls read(path) on the input as a file; riw::Error is swallowed, and its message must name
/// the file (the project's rule for bad input).
template <typename Read>
int readAsFile(const uint8_t* data, size_t size, const char* extension, Read&& read) {
  const std::string& path = scratchFile(data, size, extension);
  try {
    read(path);
  } catch (const riw::Error& e) {
    if (std::string(e.what()).find(path) == std::string::npos) {
      std::fprintf(stderr, "error without the file name: %s\n", e.what());
      std::abort();
    }
  }
  return 0;
}

}  // namespace riw::fuzz
