// Atomic writes: the file appears whole or not at all; no temporary files are left behind.
#include <riw/core/atomic_file.hpp>
#include <riw/core/error.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>

#include "test_support.hpp"

namespace riw {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using test::TempDir;

/// Every file below dir (recursively), as relative paths.
std::vector<std::string> filesIn(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out.push_back(fs::relative(e.path(), dir).string());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(AtomicFile, WritesContentCreatesParentsAndLeavesNoTempFiles) {
  TempDir tmp;
  writeFileAtomic(tmp.file("a/b/out.txt"), [](std::ostream& o) { o << "hello\n"; });
  EXPECT_EQ(test::readFile(tmp.file("a/b/out.txt")), "hello\n");
  const unsigned char bytes[] = {0, 1, 2, 255};
  writeBytesAtomic(tmp.file("a/raw.bin"), bytes, sizeof(bytes));
  EXPECT_EQ(test::readFile(tmp.file("a/raw.bin")), std::string("\0\1\2\xff", 4));
  // Overwriting replaces the old content.
  writeFileAtomic(tmp.file("a/b/out.txt"), [](std::ostream& o) { o << "second"; });
  EXPECT_EQ(test::readFile(tmp.file("a/b/out.txt")), "second");
  EXPECT_EQ(filesIn(tmp.path()), (std::vector<std::string>{"a/b/out.txt", "a/raw.bin"}));
}

TEST(AtomicFile, FailureInsideTheWriterLeavesNoFile) {
  TempDir tmp;
  EXPECT_THROW(writeFileAtomic(tmp.file("out.txt"),
                               [](std::ostream& o) {
                                 o << "partial";
                                 throw Error("stopped");
                               }),
               Error);
  EXPECT_FALSE(fs::exists(tmp.file("out.txt")));
  EXPECT_TRUE(filesIn(tmp.path()).empty());
  // An existing file survives a failed rewrite unchanged.
  writeFileAtomic(tmp.file("keep.txt"), [](std::ostream& o) { o << "old"; });
  EXPECT_THROW(writeFileAtomic(tmp.file("keep.txt"), [](std::ostream&) { throw Error("no"); }), Error);
  EXPECT_EQ(test::readFile(tmp.file("keep.txt")), "old");
  EXPECT_EQ(filesIn(tmp.path()), std::vector<std::string>{"keep.txt"});
}

TEST(AtomicFile, UnwritableDestinationIsAnErrorNamingThePath) {
  TempDir tmp;
  test::writeFile(tmp.file("plain"), "x");  // a file where a directory is needed
  try {
    writeFileAtomic(tmp.file("plain/out.txt"), [](std::ostream& o) { o << "x"; });
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr(tmp.file("plain")));
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
  EXPECT_THROW(ensureDirectory(tmp.file("plain/sub")), Error);
  // Renaming onto an existing directory fails and removes the temporary file.
  fs::create_directories(tmp.file("dir"));
  EXPECT_THROW(writeFileAtomic(tmp.file("dir"), [](std::ostream& o) { o << "x"; }), Error);
  EXPECT_EQ(filesIn(tmp.path()), std::vector<std::string>{"plain"});
}

TEST(AtomicFile, ImagesRoundTripAndBadImagesFailCleanly) {
  TempDir tmp;
  cv::Mat img(7, 9, CV_16UC1);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) img.at<uint16_t>(y, x) = static_cast<uint16_t>(1000 * y + x);
  writeImageAtomic(tmp.file("ids.png"), img);
  const cv::Mat back = cv::imread(tmp.file("ids.png"), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(back.type(), CV_16UC1);
  EXPECT_EQ(cv::countNonZero(back != img), 0);
  EXPECT_THROW(writeImageAtomic(tmp.file("empty.png"), cv::Mat()), Error);
  EXPECT_THROW(writeImageAtomic(tmp.file("bad.notanimage"), img), Error);
  EXPECT_EQ(filesIn(tmp.path()), std::vector<std::string>{"ids.png"});
}

}  // namespace
}  // namespace riw
