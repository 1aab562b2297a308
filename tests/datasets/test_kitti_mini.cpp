// The real KITTI data in ../shared/data/kitti-mini: point counts, labels, moving points, poses.
#include <riw/datasets/kitti_io.hpp>
#include <riw/datasets/kitti_sequence.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include "test_support.hpp"

namespace riw {
namespace {

struct MiniSequence {
  const char* name;
  cv::Size image_size;
  size_t moving_points;    // stated in ../shared/data/README.md
  size_t moving_instances;
  uint16_t moving_class;   // the one moving class present (01: moving-car 252, 07: moving-person 254)
};

class KittiMini : public ::testing::TestWithParam<MiniSequence> {};

TEST_P(KittiMini, ScansLabelsImagesAndPosesLoad) {
  RIW_REQUIRE_DATA("kitti-mini/sequences", "kitti-mini/poses");
  const MiniSequence& m = GetParam();
  const KittiSequence seq = KittiSequence::open(test::sharedData(std::string("kitti-mini/sequences/") + m.name));
  ASSERT_EQ(seq.size(), 10u);
  EXPECT_EQ(seq.name(), m.name);
  EXPECT_TRUE(seq.hasLabels());
  EXPECT_TRUE(seq.hasImages());
  EXPECT_FALSE(seq.hasMovingMasks());
  EXPECT_EQ(seq.imageSize(), m.image_size);
  ASSERT_EQ(seq.groundTruth().size(), 10u);
  ASSERT_EQ(seq.times().size(), 10u);
  EXPECT_DOUBLE_EQ(seq.times()[0], 0.0);
  EXPECT_LT((seq.groundTruth()[0].matrix() - Eigen::Matrix4d::Identity()).norm(), 1e-6);

  size_t moving = 0;
  std::set<uint32_t> instances;
  FrameContent what;
  what.image = true;
  for (size_t i = 0; i < seq.size(); ++i) {
    const Frame f = seq.load(i, what);
    const auto bytes = std::filesystem::file_size(seq.velodynePath(i));
    EXPECT_EQ(f.scan.size(), bytes / 16) << i;
    EXPECT_GT(f.scan.size(), 100000u);  // an HDL-64E turn
    ASSERT_EQ(f.scan.label.size(), f.scan.size()) << i;
    EXPECT_TRUE(f.scan.dynamic.empty());
    EXPECT_EQ(f.image.size(), m.image_size);
    EXPECT_EQ(f.image.type(), CV_8UC3);
    ASSERT_TRUE(f.gt_pose.has_value());
    EXPECT_DOUBLE_EQ(f.timestamp, seq.times()[i]);
    for (size_t k = 0; k < f.scan.size(); ++k) {
      const uint16_t cls = labelClass(f.scan.label[k]);
      if (isMovingClass(cls)) {
        EXPECT_EQ(cls, m.moving_class);
        ++moving;
        instances.insert(f.scan.label[k]);  // class + instance
      }
    }
  }
  EXPECT_EQ(moving, m.moving_points);
  EXPECT_EQ(instances.size(), m.moving_instances);
}

INSTANTIATE_TEST_SUITE_P(Real, KittiMini,
                         ::testing::Values(MiniSequence{"01", {1241, 376}, 3152, 6, 252},
                                           MiniSequence{"07", {1226, 370}, 1792, 2, 254}),
                         [](const auto& info) { return std::string("seq") + info.param.name; });

TEST(KittiMiniProjection, ForwardPointsLandInImage2) {
  RIW_REQUIRE_DATA("kitti-mini/sequences", "kitti-mini/poses");
  // The velodyne sits ~0.27 m behind camera 0; points 8-40 m ahead within +-20 deg project into
  // image_2 with P2 * Tr (the HDL-64E covers ~+2..-25 deg, the camera ~+-13 deg vertically).
  const KittiSequence seq = KittiSequence::open(test::sharedData("kitti-mini/sequences/07"));
  const Frame f = seq.load(0, FrameContent{});
  const PinholeCamera cam = seq.calibration().camera(2, seq.imageSize().width, seq.imageSize().height);
  size_t ahead = 0, inside = 0;
  for (const auto& p : f.scan.xyz) {
    const double x = p.x(), y = p.y(), z = p.z();
    if (x < 8 || x > 40 || std::abs(y) > 0.36 * x || z < -1.5 || z > 0.0) continue;  // |atan(y/x)| < 20 deg
    ++ahead;
    const auto uv = seq.calibration().projectVelodyne(2, p.cast<double>());
    if (uv && cam.inImage(*uv)) ++inside;
  }
  ASSERT_GT(ahead, 1000u);
  EXPECT_GT(static_cast<double>(inside) / ahead, 0.99);
}

}  // namespace
}  // namespace riw
