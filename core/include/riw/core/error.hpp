#pragma once
// One exception type for bad input and runtime failures. Its message is the one line the
// CLI prints: "FILE:LINE: what went wrong" (or "FILE: ..." when there is no line).
#include <stdexcept>
#include <string>

namespace riw {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

/// Formats "file:line: message" (line <= 0 leaves the line out) and throws riw::Error.
[[noreturn]] void throwFileError(const std::string& file, long line, const std::string& message);

/// The file name part of a path, as used in error messages.
std::string baseName(const std::string& path);

}  // namespace riw
