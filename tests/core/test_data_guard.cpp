// RIW_REQUIRE_DATA: a real-data test whose data is missing fails when ../shared/data exists.
#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include "test_support.hpp"

namespace riw {
namespace {

void requireAMissingFolder() { RIW_REQUIRE_DATA("kitti-mini", "no-such-folder-of-the-shared-data"); }

TEST(DataGuard, NamesTheFirstMissingPath) {
  EXPECT_EQ(test::missingSharedData({}), "");
  EXPECT_EQ(test::missingSharedData({"no-such-folder-a", "no-such-folder-b"}), "no-such-folder-a");
}

TEST(DataGuard, AMissingFolderFailsTheTestWhenTheSharedDataExists) {
  if (!std::filesystem::exists(test::sharedData())) GTEST_SKIP() << "no " << test::sharedData() << " (the guard skips then)";
  EXPECT_FATAL_FAILURE(requireAMissingFolder(), "missing");
  EXPECT_FATAL_FAILURE(requireAMissingFolder(), "no-such-folder-of-the-shared-data");
}

}  // namespace
}  // namespace riw
