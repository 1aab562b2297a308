#include <riw/core/error.hpp>
#include <riw/segmentation/oracle_segmenter.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <thread>

namespace riw {
namespace {

/// Identity-like calibration: velodyne x forward maps to camera z (KITTI axes), f = 100.
KittiCalibration simpleCalib() {
  KittiCalibration c;
  for (auto& P : c.P) {
    P.setZero();
    P(0, 0) = 100; P(0, 2) = 50; P(1, 1) = 100; P(1, 2) = 40; P(2, 2) = 1;
  }
  Eigen::Matrix3d R;
  R << 0, -1, 0, 0, 0, -1, 1, 0, 0;  // cam x = -velo y, cam y = -velo z, cam z = velo x
  c.T_cam0_velo = SE3(R, Eigen::Vector3d::Zero());
  return c;
}

TEST(Registry, BuiltinsAndUnknownNames) {
  const SegmenterRegistry r = SegmenterRegistry::withBuiltins();
  EXPECT_TRUE(r.has("none"));
  EXPECT_TRUE(r.has("oracle"));
  try {
    r.create("riwnet-typo");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("known: none, oracle"), std::string::npos);
  }
  auto none = r.create("none");
  const InstanceMasks m = none->segment(cv::Mat::zeros(5, 7, CV_8UC3), {}, {});
  EXPECT_EQ(m.ids.size(), cv::Size(7, 5));
  EXPECT_EQ(cv::countNonZero(m.ids), 0);
}


TEST(Registry, ThreadedSegmentersBesideThePipelineGetHalfTheCores) {
  SegmenterRegistry r = SegmenterRegistry::withBuiltins();
  SegmenterOptions seen;
  r.add("threaded-probe", [&seen](const SegmenterOptions& o) {
    seen = o;
    return SegmenterRegistry::withBuiltins().create("none");
  }, /*threaded=*/true);
  const std::string half = std::to_string(std::max(1u, std::thread::hardware_concurrency() / 2));
  r.createBesidePipeline("threaded-probe", {{"model", "m.pt"}});
  EXPECT_EQ(seen.at("threads"), half);
  EXPECT_EQ(seen.at("model"), "m.pt");
  r.createBesidePipeline("threaded-probe", {{"threads", "3"}});
  EXPECT_EQ(seen.at("threads"), "3");  // the user's choice wins
  r.create("threaded-probe", {});
  EXPECT_EQ(seen.count("threads"), 0u);  // plain create passes the options as given
  // Single-threaded segmenters get no threads option.
  EXPECT_EQ(r.besidePipelineOptions("oracle", {}).count("threads"), 0u);
  EXPECT_NO_THROW(r.createBesidePipeline("oracle", {}));
  EXPECT_THROW(r.createBesidePipeline("no-such", {}), Error);
}

TEST(Oracle, RejectsABadSplatRadius) {
  const SegmenterRegistry r = SegmenterRegistry::withBuiltins();
  for (const char* bad : {"x", "3x", "-1", "65", "99999999999999"}) {
    try {
      r.create("oracle", {{"splat_radius", bad}});
      FAIL() << bad;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("splat_radius must be an integer"), std::string::npos) << e.what();
    }
  }
  EXPECT_NO_THROW(r.create("oracle", {{"splat_radius", "0"}, {"threads", "1"}}));
}
TEST(Oracle, ProjectsMovingLabelsOnly) {
  const KittiCalibration calib = simpleCalib();
  PointCloud scan;
  // Point at 10 m straight ahead -> pixel (50, 40); one 0.5 m left -> u = 50 - 100*0.5/10 = 45.
  scan.push(Eigen::Vector3f(10, 0, 0), 0.f);
  scan.label.push_back(makeLabel(252, 3));
  scan.push(Eigen::Vector3f(10, 0.5f, 0), 0.f);
  scan.label.push_back(makeLabel(10, 4));  // parked car: static
  scan.push(Eigen::Vector3f(-10, 0, 0), 0.f);  // behind the camera
  scan.label.push_back(makeLabel(252, 5));
  const InstanceMasks m = masksFromLabels(scan, calib, {100, 80}, 1);
  EXPECT_EQ(m.ids.at<uint16_t>(40, 50), 3);
  EXPECT_EQ(m.ids.at<uint16_t>(41, 50), 3);  // splat radius 1
  EXPECT_EQ(m.ids.at<uint16_t>(40, 45), 0);
  EXPECT_EQ(cv::countNonZero(m.ids), 5);      // the radius-1 disc
  EXPECT_EQ(m.scores.count(5), 0u);
}

TEST(Oracle, BinaryMaskDilation) {
  InstanceMasks m;
  m.ids = cv::Mat::zeros(20, 20, CV_16UC1);
  m.ids.at<uint16_t>(10, 10) = 2;
  m.scores[2] = 1.f;
  EXPECT_EQ(cv::countNonZero(m.binary(0)), 1);
  // OpenCV 5x5 ellipse: rows 00100/11111/11111/11111/00100 -> 17 pixels.
  EXPECT_EQ(cv::countNonZero(m.binary(2)), 17);
}

}  // namespace
}  // namespace riw
