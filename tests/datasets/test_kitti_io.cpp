// KITTI / SemanticKITTI readers and writers: round trips and one-line errors for bad input.
#include <riw/core/error.hpp>
#include <riw/datasets/kitti_io.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>

#include "test_support.hpp"

namespace riw {
namespace {

using ::testing::HasSubstr;
using test::TempDir;

/// The message of the riw::Error thrown by f, from the file's base name on; checks it is one line.
template <typename F>
std::string errorFrom(F&& f, const std::string& base) {
  try {
    f();
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    const auto at = msg.find(base);
    EXPECT_NE(at, std::string::npos) << msg;
    return at == std::string::npos ? msg : msg.substr(at);
  }
  ADD_FAILURE() << "no riw::Error";
  return "";
}

TEST(KittiIo, PosesRoundTrip) {
  TempDir tmp;
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<SE3> poses;
  for (int i = 0; i < 50; ++i) {
    Vector6d xi;
    for (int k = 0; k < 6; ++k) xi[k] = n(rng) * (k < 3 ? 100.0 : 1.0);
    poses.push_back(SE3::exp(xi));
  }
  kitti::writePoses(tmp.file("poses/00.txt"), poses);
  const auto back = kitti::readPoses(tmp.file("poses/00.txt"));
  ASSERT_EQ(back.size(), poses.size());
  for (size_t i = 0; i < poses.size(); ++i) EXPECT_LT((back[i].matrix() - poses[i].matrix()).norm(), 1e-9) << i;
  // Exactly the KITTI line format: 12 numbers, %e style.
  const std::string text = test::readFile(tmp.file("poses/00.txt"));
  const std::string first = text.substr(0, text.find('\n'));
  EXPECT_EQ(std::count(first.begin(), first.end(), ' '), 11);
  EXPECT_THAT(first, HasSubstr("e+"));
}

TEST(KittiIo, TimesRoundTrip) {
  TempDir tmp;
  const std::vector<double> times = {0.0, 0.1038752, 0.2078941, 12.5, 454.1};
  kitti::writeTimes(tmp.file("times.txt"), times);
  const auto back = kitti::readTimes(tmp.file("times.txt"));
  ASSERT_EQ(back.size(), times.size());
  for (size_t i = 0; i < times.size(); ++i) EXPECT_NEAR(back[i], times[i], 1e-6 * std::max(1.0, times[i]));
  EXPECT_EQ(test::readFile(tmp.file("times.txt")).substr(0, 26), "0.000000e+00\n1.038752e-01\n");
}

TEST(KittiIo, VelodyneAndLabelsRoundTripExactly) {
  TempDir tmp;
  PointCloud c;
  std::vector<uint32_t> labels;
  for (int i = 0; i < 1000; ++i) {
    c.push(Eigen::Vector3f(0.01f * i, -0.5f * i, 1e-3f * i - 1.7f), (i % 100) / 100.0f);
    labels.push_back(makeLabel(static_cast<uint16_t>(i % 260), static_cast<uint16_t>(i)));
  }
  kitti::writeVelodyne(tmp.file("velodyne/000000.bin"), c);
  kitti::writeLabels(tmp.file("labels/000000.label"), labels);
  EXPECT_EQ(std::filesystem::file_size(tmp.file("velodyne/000000.bin")), 16000u);
  EXPECT_EQ(std::filesystem::file_size(tmp.file("labels/000000.label")), 4000u);
  const PointCloud back = kitti::readVelodyne(tmp.file("velodyne/000000.bin"));
  ASSERT_EQ(back.size(), c.size());
  for (size_t i = 0; i < c.size(); ++i) {
    EXPECT_EQ(back.xyz[i], c.xyz[i]);
    EXPECT_EQ(back.intensity[i], c.intensity[i]);
  }
  EXPECT_EQ(kitti::readLabels(tmp.file("labels/000000.label"), c.size()), labels);
  EXPECT_EQ(kitti::frameName(42), "000042");
  EXPECT_EQ(kitti::frameName(4540), "004540");
}

TEST(KittiIo, BadBinaryFilesGiveOneLineErrorsNamingTheFile) {
  TempDir tmp;
  test::writeFile(tmp.file("short.bin"), std::string(17, '\0'));
  EXPECT_EQ(errorFrom([&] { kitti::readVelodyne(tmp.file("short.bin")); }, "short.bin"),
            "short.bin: truncated scan: 17 bytes is not a multiple of 16");
  float nan_point[8] = {1, 2, 3, 0.5f, 4, std::nanf(""), 6, 0.5f};
  std::string bytes(sizeof(nan_point), '\0');
  std::memcpy(bytes.data(), nan_point, sizeof(nan_point));
  test::writeFile(tmp.file("nan.bin"), bytes);
  EXPECT_EQ(errorFrom([&] { kitti::readVelodyne(tmp.file("nan.bin")); }, "nan.bin"),
            "nan.bin: point 1 has a non-finite value");
  EXPECT_THAT(errorFrom([&] { kitti::readVelodyne(tmp.file("missing.bin")); }, "missing.bin"),
              HasSubstr("missing.bin: cannot open"));
  std::filesystem::create_directories(tmp.file("dir.bin"));
  errorFrom([&] { kitti::readVelodyne(tmp.file("dir.bin")); }, "dir.bin");

  test::writeFile(tmp.file("a.label"), std::string(12, '\0'));
  EXPECT_EQ(errorFrom([&] { kitti::readLabels(tmp.file("a.label"), 4); }, "a.label"), "a.label: has 3 labels for 4 points");
  test::writeFile(tmp.file("b.label"), std::string(6, '\0'));
  EXPECT_EQ(errorFrom([&] { kitti::readLabels(tmp.file("b.label")); }, "b.label"),
            "b.label: truncated label file: size is not a multiple of 4");
}

TEST(KittiIo, BadTextFilesNameFileAndLine) {
  TempDir tmp;
  const std::string ok = "1 0 0 0 0 1 0 0 0 0 1 0\n";
  test::writeFile(tmp.file("poses.txt"), ok + ok + "1 0 0 0 0 1 0 0 0 0 1\n");
  EXPECT_EQ(errorFrom([&] { kitti::readPoses(tmp.file("poses.txt")); }, "poses.txt"),
            "poses.txt:3: expected 12 numbers, found 11");
  test::writeFile(tmp.file("poses.txt"), ok + "1 0 0 nan 0 1 0 0 0 0 1 0\n");
  EXPECT_EQ(errorFrom([&] { kitti::readPoses(tmp.file("poses.txt")); }, "poses.txt"),
            "poses.txt:2: not a finite number: 'nan'");
  test::writeFile(tmp.file("poses.txt"), "hello world\n");
  EXPECT_EQ(errorFrom([&] { kitti::readPoses(tmp.file("poses.txt")); }, "poses.txt"),
            "poses.txt:1: not a finite number: 'hello'");
  test::writeFile(tmp.file("poses.txt"), ok + "\n" + "1 0 0 inf 0 1 0 0 0 0 1 0\n");  // blank lines still count
  EXPECT_EQ(errorFrom([&] { kitti::readPoses(tmp.file("poses.txt")); }, "poses.txt"),
            "poses.txt:3: not a finite number: 'inf'");
  EXPECT_EQ(errorFrom([&] { kitti::readPoses(tmp.file("none.txt")); }, "none.txt"), "none.txt: cannot open pose file");
  // Rotation blocks: %e rounding (1e-7) is re-orthonormalised, zeros and mirrors are refused.
  test::writeFile(tmp.file("poses.txt"), ok + "9.999999e-01 1.2e-07 0 0 -1.2e-07 1.0000001 0 0 0 0 1 0\n");
  EXPECT_EQ(kitti::readPoses(tmp.file("poses.txt")).size(), 2u);
  test::writeFile(tmp.file("poses.txt"), ok + "0 0 0 1 0 0 0 2 0 0 0 3\n");
  EXPECT_EQ(errorFrom([&] { kitti::readPoses(tmp.file("poses.txt")); }, "poses.txt"),
            "poses.txt:2: the rotation block is not orthonormal (|R R^T - I| up to 1)");
  test::writeFile(tmp.file("poses.txt"), "-1 0 0 0 0 1 0 0 0 0 1 0\n");
  EXPECT_EQ(errorFrom([&] { kitti::readPoses(tmp.file("poses.txt")); }, "poses.txt"),
            "poses.txt:1: the rotation block is a reflection (determinant < 0)");

  test::writeFile(tmp.file("times.txt"), "0.0\n0.1 0.2\n");
  EXPECT_EQ(errorFrom([&] { kitti::readTimes(tmp.file("times.txt")); }, "times.txt"),
            "times.txt:2: expected 1 number, found 2");
  test::writeFile(tmp.file("times.txt"), "0.0\nfast\n");
  EXPECT_EQ(errorFrom([&] { kitti::readTimes(tmp.file("times.txt")); }, "times.txt"),
            "times.txt:2: not a finite number: 'fast'");
}

}  // namespace
}  // namespace riw
