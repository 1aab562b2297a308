// InstanceMasks::binary, SemanticKITTI label helpers and plot rendering.
#include <riw/core/error.hpp>
#include <riw/core/plot.hpp>
#include <riw/core/point_cloud.hpp>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>

#include "test_support.hpp"

namespace riw {
namespace {

TEST(InstanceMasks, BinaryMarksInstancesAndDilates) {
  InstanceMasks m;
  EXPECT_TRUE(m.binary().empty());
  m.ids = cv::Mat::zeros(30, 40, CV_16UC1);
  m.ids.at<uint16_t>(10, 10) = 3;
  m.ids.at<uint16_t>(20, 30) = 700;
  m.scores = {{3, 0.9f}, {700, 0.5f}};
  const cv::Mat b = m.binary();
  ASSERT_EQ(b.type(), CV_8UC1);
  EXPECT_EQ(cv::countNonZero(b), 2);
  EXPECT_EQ(b.at<uint8_t>(10, 10), 255);
  EXPECT_EQ(b.at<uint8_t>(20, 30), 255);
  // Radius 2: a disc; (10, 12) and (12, 10) are 2 px away (inside), (12, 12) is 2.83 px away (outside).
  const cv::Mat d = m.binary(2);
  EXPECT_EQ(d.at<uint8_t>(10, 12), 255);
  EXPECT_EQ(d.at<uint8_t>(12, 10), 255);
  EXPECT_EQ(d.at<uint8_t>(8, 10), 255);
  EXPECT_EQ(d.at<uint8_t>(12, 12), 0);
  EXPECT_EQ(d.at<uint8_t>(10, 13), 0);
  EXPECT_EQ(cv::countNonZero(d), 2 * cv::countNonZero(d(cv::Rect(5, 5, 11, 11))));
  EXPECT_FALSE(m.empty());
}

TEST(Labels, SemanticKittiEncoding) {
  const uint32_t l = makeLabel(252, 7);
  EXPECT_EQ(l, (7u << 16) | 252u);
  EXPECT_EQ(labelClass(l), 252);
  EXPECT_EQ(labelInstance(l), 7);
  EXPECT_TRUE(isMovingClass(252));
  EXPECT_TRUE(isMovingClass(259));
  EXPECT_FALSE(isMovingClass(251));
  EXPECT_FALSE(isMovingClass(10));  // parked car
}

TEST(Plot, RendersANonBlankImageOfTheRequestedSize) {
  PlotSeries line;
  line.name = "gt";
  line.color = cv::Scalar(200, 80, 30);
  line.thickness = 3;
  PlotSeries dots;
  dots.name = "est";
  dots.color = cv::Scalar(40, 40, 220);
  dots.markers = true;
  for (int i = 0; i <= 50; ++i) {
    line.x.push_back(i);
    line.y.push_back(std::sin(0.2 * i) * 10);
    dots.x.push_back(i);
    dots.y.push_back(std::cos(0.2 * i) * 10);
  }
  PlotOptions opt;
  opt.width = 640;
  opt.height = 480;
  opt.title = "test";
  const cv::Mat img = renderPlot({line, dots}, opt);
  ASSERT_EQ(img.type(), CV_8UC3);
  EXPECT_EQ(img.cols, 640);
  EXPECT_EQ(img.rows, 480);
  auto countColor = [&](const cv::Scalar& c) {
    cv::Mat hit;
    cv::inRange(img, c, c, hit);
    return cv::countNonZero(hit);
  };
  EXPECT_GT(countColor(line.color), 300);  // the polyline's core pixels
  EXPECT_GT(countColor(dots.color), 51 * 10);  // 51 filled discs
  EXPECT_LT(countColor(cv::Scalar(255, 255, 255)), 640 * 480);

  opt.equal_aspect = true;
  opt.width = 300;
  opt.height = 200;
  const cv::Mat top = renderPlot({line}, opt);
  EXPECT_EQ(top.size(), cv::Size(300, 200));

  test::TempDir tmp;
  savePlot(tmp.file("plot.png"), {line, dots}, opt);
  const cv::Mat back = cv::imread(tmp.file("plot.png"));
  EXPECT_EQ(back.size(), cv::Size(300, 200));

  // Degenerate input (no finite points) still renders axes without crashing.
  PlotSeries nan;
  nan.x = {std::nan(""), 1};
  nan.y = {1, std::nan("")};
  EXPECT_EQ(renderPlot({nan}, PlotOptions{}).size(), cv::Size(PlotOptions{}.width, PlotOptions{}.height));
}

}  // namespace
}  // namespace riw
