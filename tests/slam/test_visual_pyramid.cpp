// Image pyramid, per-level intrinsics and LiDAR sparse depth of the visual front end.
#include "test_support.hpp"

#include <riw/core/error.hpp>
#include <riw/slam/visual/image_pyramid.hpp>
#include <riw/slam/visual/sparse_depth.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace riw::visual {
namespace {

cv::Mat ramp(int w, int h, float a, float b, float c) {
  cv::Mat m(h, w, CV_32F);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) m.at<float>(v, u) = a * u + b * v + c;
  return m;
}

TEST(VisualPyramid, LevelsAverageTwoByTwoBlocks) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> U(0, 255);
  cv::Mat img(37, 50, CV_32F);
  for (int v = 0; v < img.rows; ++v)
    for (int u = 0; u < img.cols; ++u) img.at<float>(v, u) = U(rng);
  const ImagePyramid pyr(img, 3);
  ASSERT_EQ(pyr.levels(), 3);
  EXPECT_EQ(pyr.width(1), 25);
  EXPECT_EQ(pyr.height(1), 18);  // odd trailing row dropped
  EXPECT_EQ(pyr.width(2), 12);
  EXPECT_EQ(pyr.height(2), 9);
  for (int v = 0; v < pyr.height(1); ++v)
    for (int u = 0; u < pyr.width(1); ++u) {
      const float mean = 0.25f * (img.at<float>(2 * v, 2 * u) + img.at<float>(2 * v, 2 * u + 1) +
                                  img.at<float>(2 * v + 1, 2 * u) + img.at<float>(2 * v + 1, 2 * u + 1));
      ASSERT_NEAR(pyr.intensity(1, u, v), mean, 1e-3f);
    }
}

TEST(VisualPyramid, GradientsAreCentralDifferencesAndBilinearIsExactOnARamp) {
  // I = 3u + 2v + 7: gradient (3, 2) at level 0; level l sees (3, 2) * 2^l.
  const ImagePyramid pyr(ramp(64, 48, 3, 2, 7), 3);
  for (int l = 0; l < 3; ++l) {
    const float s = static_cast<float>(1 << l);
    const Eigen::Vector3f x = pyr.sample(l, 5.25f, 7.75f);
    EXPECT_NEAR(x[1], 3 * s, 1e-3);
    EXPECT_NEAR(x[2], 2 * s, 1e-3);
    // Level-l pixel (u, v) is the mean of level-0 pixels around 2^l (u + 0.5) - 0.5.
    const float u0 = s * (5.25f + 0.5f) - 0.5f, v0 = s * (7.75f + 0.5f) - 0.5f;
    EXPECT_NEAR(x[0], 3 * u0 + 2 * v0 + 7, 1e-2);
  }
  // Border pixels get no gradient.
  EXPECT_EQ(pyr.gradientSquared(0, 0, 10), 0.0f);
}

TEST(VisualPyramid, LevelCameraMatchesDownsampling) {
  PinholeCamera c;
  c.fx = 718.856;
  c.fy = 718.856;
  c.cx = 607.1928;
  c.cy = 185.2157;
  c.width = 1241;
  c.height = 376;
  const Eigen::Vector3d p(2.5, -1.0, 14.0);
  const Eigen::Vector2d uv0 = *c.project(p);
  for (int l = 1; l < 5; ++l) {
    const PinholeCamera cl = levelCamera(c, l);
    const Eigen::Vector2d uvl = *cl.project(p);
    const double s = 1.0 / (1 << l);
    EXPECT_NEAR(uvl.x(), (uv0.x() + 0.5) * s - 0.5, 1e-9);
    EXPECT_NEAR(uvl.y(), (uv0.y() + 0.5) * s - 0.5, 1e-9);
    EXPECT_EQ(cl.width, 1241 >> l);
  }
}

TEST(VisualPyramid, ConvertsColourAndRejectsBadImages) {
  cv::Mat bgr(20, 30, CV_8UC3, cv::Scalar(10, 100, 200));
  const cv::Mat g = toGrayFloat(bgr);
  ASSERT_EQ(g.type(), CV_32F);
  EXPECT_NEAR(g.at<float>(5, 5), 0.114 * 10 + 0.587 * 100 + 0.299 * 200, 1.0);
  EXPECT_THROW(toGrayFloat(cv::Mat()), Error);
  EXPECT_THROW(ImagePyramid(cv::Mat(20, 30, CV_8UC2, cv::Scalar(0)), 2), Error);
  EXPECT_THROW(ImagePyramid(cv::Mat(20, 30, CV_8U, cv::Scalar(0)), 4), Error);  // level 3 < 8 px
}

TEST(VisualSparseDepth, KeepsTheNearestPointPerPixel) {
  PinholeCamera c;
  c.fx = c.fy = 100;
  c.cx = 50;
  c.cy = 40;
  c.width = 100;
  c.height = 80;
  PointCloud scan;
  scan.push(Eigen::Vector3f(1.0f, 0.5f, 10.0f), 0);  // -> (60, 45), depth 10
  scan.push(Eigen::Vector3f(0.5f, 0.25f, 5.0f), 0);  // same pixel, nearer
  scan.push(Eigen::Vector3f(0.0f, 0.0f, -3.0f), 0);  // behind
  scan.push(Eigen::Vector3f(0.0f, 0.0f, 0.5f), 0);   // closer than min_depth
  scan.push(Eigen::Vector3f(std::nanf(""), 0.0f, 4.0f), 0);
  scan.push(Eigen::Vector3f(9.0f, 0.0f, 4.0f), 0);   // u = 275: outside
  scan.push(Eigen::Vector3f(-1.0f, -0.8f, 4.0f), 0); // -> (25, 20), depth 4
  scan.push(Eigen::Vector3f(-0.5f, 0.0f, 2.0f), 0);  // -> (25, 40) but flagged dynamic
  scan.dynamic.assign(scan.size(), 0);
  scan.dynamic.back() = 1;
  const cv::Mat d = projectScanToDepth(scan, SE3(), c);
  EXPECT_FLOAT_EQ(d.at<float>(45, 60), 5.0f);
  EXPECT_FLOAT_EQ(d.at<float>(20, 25), 4.0f);
  EXPECT_EQ(countDepthPixels(d), 2);
  // T_cam_sensor = +1 m along z separates the first two: (1, .5, 11) -> (59.09, 44.55) and
  // (.5, .25, 6) -> (58.33, 44.17).
  const cv::Mat d2 = projectScanToDepth(scan, SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 1)), c);
  EXPECT_FLOAT_EQ(d2.at<float>(45, 59), 11.0f);
  EXPECT_FLOAT_EQ(d2.at<float>(44, 58), 6.0f);
  c.width = 0;
  EXPECT_THROW(projectScanToDepth(scan, SE3(), c), Error);
}

TEST(VisualSparseDepth, KittiProjectionMatchesP2TimesTr) {
  RIW_REQUIRE_DATA("kitti-mini/sequences/07/calib.txt");
  const KittiCalibration calib = KittiCalibration::load(test::sharedData("kitti-mini/sequences/07/calib.txt"));
  const cv::Size size(1226, 370);
  PointCloud scan;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> X(4, 40), Y(-10, 10), Z(-1.5f, 2.0f);
  for (int i = 0; i < 300; ++i) scan.push(Eigen::Vector3f(X(rng), Y(rng), Z(rng)), 0);
  // One point at a time: the depth lands on the pixel P2 * Tr projects to (P2 has a baseline
  // offset: camera(2) and T_cam_velo(2) must carry it).
  int single = 0;
  for (size_t i = 0; i < 40; ++i) {
    const auto uv = calib.projectVelodyne(2, scan.xyz[i].cast<double>());
    PointCloud one;
    one.push(scan.xyz[i], 0);
    const cv::Mat d1 = projectScanToDepth(one, calib, size);
    if (!uv || uv->x() < 0 || uv->y() < 0 || uv->x() > size.width - 1 || uv->y() > size.height - 1) {
      EXPECT_EQ(countDepthPixels(d1), 0);
      continue;
    }
    const int u = static_cast<int>(std::lround(uv->x())), v = static_cast<int>(std::lround(uv->y()));
    EXPECT_GT(d1.at<float>(v, u), 0.0f) << "point " << i;
    ++single;
  }
  EXPECT_GT(single, 5);
  const cv::Mat d = projectScanToDepth(scan, calib, size);
  int checked = 0;
  for (size_t i = 0; i < scan.size(); ++i) {
    const auto uv = calib.projectVelodyne(2, scan.xyz[i].cast<double>());
    if (!uv) continue;
    const int u = static_cast<int>(std::lround(uv->x())), v = static_cast<int>(std::lround(uv->y()));
    if (u < 0 || v < 0 || u >= size.width || v >= size.height) continue;
    // The depth stored there is this point's camera-2 depth or a nearer point's.
    const double z = (calib.T_cam_velo(2) * scan.xyz[i].cast<double>()).z();
    EXPECT_GT(d.at<float>(v, u), 0.0f);
    EXPECT_LE(d.at<float>(v, u), z + 1e-3);
    ++checked;
  }
  EXPECT_GT(checked, 50);
}

}  // namespace
}  // namespace riw::visual
