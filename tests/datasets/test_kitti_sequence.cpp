// KittiSequence on small sequences written at run time: lazy loading of every folder and the
// errors for missing frames and mismatched counts.
#include <riw/core/atomic_file.hpp>
#include <riw/core/error.hpp>
#include <riw/datasets/kitti_io.hpp>
#include <riw/datasets/kitti_sequence.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <filesystem>

#include "test_support.hpp"

namespace riw {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using test::TempDir;

const char* kCalib =
    "P0: 700 0 600 0 0 700 180 0 0 0 1 0\n"
    "P1: 700 0 600 -380 0 700 180 0 0 0 1 0\n"
    "P2: 700 0 600 45 0 700 180 0.2 0 0 1 0.003\n"
    "P3: 700 0 600 -335 0 700 180 2 0 0 1 0.003\n"
    "Tr: 0 -1 0 0 0 0 -1 -0.08 1 0 0 -0.27\n";

/// root/sequences/05 with `n` frames: scans of 10 + i points, labels (point 0 moving), images,
/// a fog variant, moving masks, times and poses.
struct TinySequence {
  TempDir tmp;
  std::string dir;
  size_t n;
  explicit TinySequence(size_t frames = 3) : dir(tmp.file("sequences/05")), n(frames) {
    test::writeFile(tmp.file("calib.tmp"), kCalib);
    fs::create_directories(dir);
    fs::rename(tmp.file("calib.tmp"), dir + "/calib.txt");
    std::vector<SE3> poses;
    std::vector<double> times;
    for (size_t i = 0; i < n; ++i) {
      PointCloud c;
      std::vector<uint32_t> labels;
      for (size_t k = 0; k < 10 + i; ++k) {
        c.push(Eigen::Vector3f(float(k), float(i), 0.f), 0.5f);
        labels.push_back(k == 0 ? makeLabel(252, 3) : makeLabel(40, 0));
      }
      kitti::writeVelodyne(dir + "/velodyne/" + kitti::frameName(i) + ".bin", c);
      kitti::writeLabels(dir + "/labels/" + kitti::frameName(i) + ".label", labels);
      writeImageAtomic(dir + "/image_2/" + kitti::frameName(i) + ".png", cv::Mat(12, 20, CV_8UC3, cv::Scalar(10, 20, 30)));
      writeImageAtomic(dir + "/image_2_fog/" + kitti::frameName(i) + ".png", cv::Mat(12, 20, CV_8UC3, cv::Scalar(200, 200, 200)));
      cv::Mat mask = cv::Mat::zeros(12, 20, CV_16UC1);
      mask(cv::Rect(2, 3, 4, 5)).setTo(3);
      writeImageAtomic(dir + "/moving_masks_2/" + kitti::frameName(i) + ".png", mask);
      poses.push_back(SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 1.5 * i)));
      times.push_back(0.1 * i + 0.05);
    }
    kitti::writePoses(tmp.file("poses/05.txt"), poses);
    kitti::writeTimes(dir + "/times.txt", times);
  }
};

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    return e.what();
  }
  return "<no error>";
}

TEST(KittiSequence, OpensAndLoadsEveryFolderLazily) {
  TinySequence s;
  const KittiSequence seq = KittiSequence::open(s.dir);
  ASSERT_EQ(seq.size(), 3u);
  EXPECT_EQ(seq.name(), "05");
  EXPECT_TRUE(seq.hasVelodyne());
  EXPECT_TRUE(seq.hasLabels());
  EXPECT_TRUE(seq.hasImages());
  EXPECT_TRUE(seq.hasImages("image_2_fog"));
  EXPECT_FALSE(seq.hasImages("image_2_rain"));
  EXPECT_TRUE(seq.hasMovingMasks());
  EXPECT_EQ(seq.imageSize(), cv::Size(20, 12));
  EXPECT_EQ(seq.groundTruthPath(), s.tmp.file("poses/05.txt"));
  EXPECT_DOUBLE_EQ(seq.calibration().P[2](0, 3), 45);

  FrameContent all;
  all.image = true;
  all.moving_mask = true;
  all.image_variant = "image_2_fog";
  const Frame f = seq.load(2, all);
  EXPECT_EQ(f.index, 2u);
  EXPECT_NEAR(f.timestamp, 0.25, 1e-9);
  ASSERT_EQ(f.scan.size(), 12u);
  EXPECT_EQ(f.scan.xyz[5], Eigen::Vector3f(5, 2, 0));
  ASSERT_EQ(f.scan.label.size(), 12u);
  EXPECT_EQ(labelClass(f.scan.label[0]), 252);
  EXPECT_EQ(labelInstance(f.scan.label[0]), 3);
  EXPECT_EQ(labelClass(f.scan.label[1]), 40);
  EXPECT_TRUE(f.scan.dynamic.empty());  // labels are ground truth; flags are the pipeline's business
  EXPECT_EQ(f.image.at<cv::Vec3b>(0, 0), cv::Vec3b(200, 200, 200));
  ASSERT_EQ(f.moving_mask.type(), CV_16UC1);
  EXPECT_EQ(cv::countNonZero(f.moving_mask == 3), 20);
  ASSERT_TRUE(f.gt_pose.has_value());
  EXPECT_NEAR(f.gt_pose->translation().z(), 3.0, 1e-12);

  // Defaults: scan + labels only.
  const Frame g = seq.load(0);
  EXPECT_EQ(g.scan.size(), 10u);
  EXPECT_TRUE(g.image.empty());
  EXPECT_TRUE(g.moving_mask.empty());
  // A variant that does not exist gives an empty image, not an error.
  FrameContent rain;
  rain.image = true;
  rain.image_variant = "image_2_rain";
  EXPECT_TRUE(seq.load(1, rain).image.empty());
  EXPECT_THAT(errorOf([&] { seq.load(3); }), HasSubstr("frame 3 out of range"));
}

TEST(KittiSequence, MissingFrameInTheMiddleIsNamed) {
  TinySequence s(4);
  fs::remove(s.dir + "/velodyne/000002.bin");
  EXPECT_EQ(errorOf([&] { KittiSequence::open(s.dir); }), s.dir + "/velodyne/000002.bin: missing frame 2 of 4");
}

TEST(KittiSequence, MissingImageOrLabelIsNamed) {
  {
    TinySequence s(4);
    fs::remove(s.dir + "/image_2/000001.png");
    EXPECT_EQ(errorOf([&] { KittiSequence::open(s.dir); }), s.dir + "/image_2/000001.png: missing frame 1 of 4");
  }
  {
    TinySequence s(4);
    fs::remove(s.dir + "/labels/000003.label");
    EXPECT_EQ(errorOf([&] { KittiSequence::open(s.dir); }), s.dir + "/labels/000003.label: missing frame 3 of 4");
  }
}

TEST(KittiSequence, CountMismatchesNameTheFile) {
  {
    TinySequence s;
    kitti::writeTimes(s.dir + "/times.txt", {0.0, 0.1});
    EXPECT_EQ(errorOf([&] { KittiSequence::open(s.dir); }), s.dir + "/times.txt: has 2 timestamps for 3 frames");
  }
  {
    TinySequence s;
    kitti::writePoses(s.tmp.file("poses/05.txt"), std::vector<SE3>(4));
    EXPECT_THAT(errorOf([&] { KittiSequence::open(s.dir); }), HasSubstr("poses/05.txt: has 4 poses for 3 frames"));
    // An explicit ground-truth file replaces the default one.
    kitti::writePoses(s.tmp.file("gt.txt"), std::vector<SE3>(3));
    EXPECT_EQ(KittiSequence::open(s.dir, s.tmp.file("gt.txt")).groundTruth().size(), 3u);
    EXPECT_THAT(errorOf([&] { KittiSequence::open(s.dir, s.tmp.file("nope.txt")); }), HasSubstr("nope.txt: cannot open"));
  }
  {
    TinySequence s;
    kitti::writeLabels(s.dir + "/labels/000001.label", std::vector<uint32_t>(5, 0));
    const KittiSequence seq = KittiSequence::open(s.dir);  // counts are checked lazily, per frame
    EXPECT_EQ(errorOf([&] { seq.load(1); }), s.dir + "/labels/000001.label: has 5 labels for 11 points");
  }
  {
    TinySequence s;
    test::writeFile(s.dir + "/velodyne/000001.bin", std::string(33, '\0'));
    const KittiSequence seq = KittiSequence::open(s.dir);
    EXPECT_THAT(errorOf([&] { seq.load(1); }), HasSubstr("velodyne/000001.bin: truncated scan"));
  }
}

TEST(KittiSequence, UnusableDirectoriesAreErrors) {
  TempDir tmp;
  EXPECT_THAT(errorOf([&] { KittiSequence::open(tmp.file("none")); }), HasSubstr("not a sequence directory"));
  fs::create_directories(tmp.file("seq"));
  EXPECT_THAT(errorOf([&] { KittiSequence::open(tmp.file("seq")); }), HasSubstr("seq/calib.txt: cannot open"));
  test::writeFile(tmp.file("seq/calib.txt"), kCalib);
  EXPECT_THAT(errorOf([&] { KittiSequence::open(tmp.file("seq")); }), HasSubstr("no frames"));
}

TEST(KittiSequence, CameraOnlySequenceWithoutTimes) {
  TinySequence s;
  fs::remove_all(s.dir + "/velodyne");
  fs::remove_all(s.dir + "/labels");
  fs::remove(s.dir + "/times.txt");
  const KittiSequence seq = KittiSequence::open(s.dir);
  EXPECT_EQ(seq.size(), 3u);
  EXPECT_FALSE(seq.hasVelodyne());
  EXPECT_FALSE(seq.hasLabels());
  FrameContent what;
  what.image = true;
  const Frame f = seq.load(2, what);
  EXPECT_TRUE(f.scan.empty());
  EXPECT_FALSE(f.image.empty());
  EXPECT_NEAR(f.timestamp, 0.2, 1e-12);  // nominal 10 Hz
}

}  // namespace
}  // namespace riw
