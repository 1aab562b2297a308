#include <riw/core/error.hpp>
#include <riw/core/frame_range.hpp>

#include <algorithm>

namespace riw {

std::pair<size_t, size_t> parseFrameRange(const std::string& text, size_t n) {
  if (text.empty()) return {0, n};
  const auto colon = text.find(':');
  if (colon == std::string::npos) throw Error("--frames '" + text + "': expected A:B");
  auto parse = [&](const std::string& s, size_t fallback) -> size_t {
    if (s.empty()) return fallback;
    // Digits only, at most 18 of them: no sign, no overflow.
    if (s.size() > 18 || s.find_first_not_of("0123456789") != std::string::npos)
      throw Error("--frames '" + text + "': '" + s + "' is not a frame number");
    return static_cast<size_t>(std::stoull(s));
  };
  const size_t begin = parse(text.substr(0, colon), 0);
  const size_t end = std::min(parse(text.substr(colon + 1), n), n);
  if (begin >= end) throw Error("--frames '" + text + "': empty range (the sequence has " + std::to_string(n) + " frames)");
  return {begin, end};
}

}  // namespace riw
