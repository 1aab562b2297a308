// --segmenter-option parsing and per-segmenter routing (compare) on hand-made inputs.
#include <riw/core/error.hpp>
#include <riw/segmentation/motion_segmenter.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "test_support.hpp"

namespace riw {
namespace {

TEST(SegmenterOptions, KeyValueItemsLaterKeysWinAndValuesMayHoldEquals) {
  const SegmenterOptions o = parseSegmenterOptions({"model=a.pt", "score_threshold=0.4", "model=b.pt", "path=x=y", "empty="});
  EXPECT_EQ(o.at("model"), "b.pt");
  EXPECT_EQ(o.at("score_threshold"), "0.4");
  EXPECT_EQ(o.at("path"), "x=y");
  EXPECT_EQ(o.at("empty"), "");
  EXPECT_EQ(o.size(), 4u);
  EXPECT_TRUE(parseSegmenterOptions({}).empty());
}

TEST(SegmenterOptions, ItemsWithoutKeyOrEqualsAreErrors) {
  using ::testing::HasSubstr;
  EXPECT_THAT(test::errorOf([] { parseSegmenterOptions({"model"}); }), HasSubstr("expects KEY=VALUE, got 'model'"));
  EXPECT_THAT(test::errorOf([] { parseSegmenterOptions({"=x"}); }), HasSubstr("got '=x'"));
}

TEST(SegmenterOptions, NamedItemsGoToTheirSegmenterOnly) {
  const std::vector<std::string> items = {"riwnet:model=net.pt", "threads=1", "oracle:splat_radius=2",
                                          "riwnet-big:model=big.pt", "url=http://host:80/x"};
  EXPECT_EQ(segmenterOptionItemsFor("riwnet", items),
            (std::vector<std::string>{"model=net.pt", "threads=1", "url=http://host:80/x"}));
  EXPECT_EQ(segmenterOptionItemsFor("oracle", items),
            (std::vector<std::string>{"threads=1", "splat_radius=2", "url=http://host:80/x"}));
  // A name that only starts like another segmenter's does not take its items.
  EXPECT_EQ(segmenterOptionItemsFor("riwnet-big", items),
            (std::vector<std::string>{"threads=1", "model=big.pt", "url=http://host:80/x"}));
  EXPECT_EQ(segmenterOptionItemsFor("none", items), (std::vector<std::string>{"threads=1", "url=http://host:80/x"}));
}

}  // namespace
}  // namespace riw
