#pragma once
// The CLI's --frames A:B: frames A..B-1 of a sequence; "A:" and ":B" are open-ended, B is
// clamped to the sequence's length.
#include <cstddef>
#include <string>
#include <utility>

namespace riw {

/// [begin, end) for `text` ("" = the whole sequence). Throws riw::Error quoting the option on a
/// malformed or empty range.
std::pair<size_t, size_t> parseFrameRange(const std::string& text, size_t num_frames);

}  // namespace riw
