// --frames A:B parsing on hand-made inputs.
#include <riw/core/error.hpp>
#include <riw/core/frame_range.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "test_support.hpp"

namespace riw {
namespace {

using Range = std::pair<size_t, size_t>;

TEST(FrameRange, OpenEndsClampAndTheWholeSequence) {
  EXPECT_EQ(parseFrameRange("", 10), Range(0, 10));
  EXPECT_EQ(parseFrameRange("2:5", 10), Range(2, 5));
  EXPECT_EQ(parseFrameRange("3:", 10), Range(3, 10));
  EXPECT_EQ(parseFrameRange(":4", 10), Range(0, 4));
  EXPECT_EQ(parseFrameRange(":", 10), Range(0, 10));
  EXPECT_EQ(parseFrameRange("7:1000", 10), Range(7, 10));  // B is clamped to the sequence
}

TEST(FrameRange, MalformedAndEmptyRangesQuoteTheOption) {
  using ::testing::HasSubstr;
  EXPECT_THAT(test::errorOf([] { parseFrameRange("5", 10); }), HasSubstr("--frames '5': expected A:B"));
  EXPECT_THAT(test::errorOf([] { parseFrameRange("-1:5", 10); }), HasSubstr("'-1' is not a frame number"));
  EXPECT_THAT(test::errorOf([] { parseFrameRange("a:5", 10); }), HasSubstr("'a' is not a frame number"));
  EXPECT_THAT(test::errorOf([] { parseFrameRange("1:5x", 10); }), HasSubstr("'5x' is not a frame number"));
  EXPECT_THAT(test::errorOf([] { parseFrameRange("99999999999999999999:", 10); }), HasSubstr("is not a frame number"));
  EXPECT_THAT(test::errorOf([] { parseFrameRange("5:3", 10); }), HasSubstr("empty range (the sequence has 10 frames)"));
  EXPECT_THAT(test::errorOf([] { parseFrameRange("10:", 10); }), HasSubstr("empty range"));
  EXPECT_THAT(test::errorOf([] { parseFrameRange(":", 0); }), HasSubstr("empty range"));
}

}  // namespace
}  // namespace riw
