// The lidar-motion segmenter's kept scans (scan_store.hpp): an entry lives while the caller's
// scan of its frame has the same points, its image is built once, evicted images are recycled;
// the segmenter does not trust a frame index alone.
#include <riw/lidar_motion/lidar_motion_segmenter.hpp>
#include <riw/lidar_motion/scan_store.hpp>

#include <gtest/gtest.h>

#include <limits>

#include "slam/box_scene.hpp"

namespace riw::lidar_motion {
namespace {

using slam::box_scene::Box;
using slam::box_scene::castScan;
using slam::box_scene::poseAt;

const Box kParkedCar{{14.f, -1.f, 0.f}, {18.f, 1.f, 1.5f}};

TEST(ScanStore, KeepsAnEntryWhileItsPointsAreTheSame) {
  ScanStore store(slam::RangeImageGeometry{}, ProjectiveAlignmentConfig{});
  PointCloud a = castScan(0.f, {kParkedCar});
  a.push({std::numeric_limits<float>::quiet_NaN(), 0.f, 0.f}, 1.f);  // NaN equals itself here
  bool kept = true;
  ScanStore::Entry& first = store.hold(5, a, &kept);
  EXPECT_FALSE(kept);
  EXPECT_EQ(first.scan.size(), a.size());
  first.T_world = poseAt(5.f);
  const NeighbourImage* image = &store.image(first);
  ScanStore::Entry& again = store.hold(5, a, &kept);
  EXPECT_TRUE(kept);
  EXPECT_EQ(&again, &first);
  EXPECT_TRUE(again.T_world);
  EXPECT_EQ(&store.image(again), image);  // not rebuilt

  PointCloud b = a;
  b.xyz[100].x() += 0.01f;
  ScanStore::Entry& other = store.hold(5, b, &kept);
  EXPECT_FALSE(kept);
  EXPECT_FALSE(other.T_world);
  EXPECT_FALSE(other.image);
  EXPECT_FLOAT_EQ(other.scan.xyz[100].x(), b.xyz[100].x());
  EXPECT_EQ(&store.image(other).scan(), &other.scan);
}

TEST(ScanStore, DropsEarlierFramesAndRecyclesTheirImages) {
  ScanStore store(slam::RangeImageGeometry{}, ProjectiveAlignmentConfig{});
  std::vector<PointCloud> scans;
  for (int i = 0; i < 5; ++i) scans.push_back(castScan(static_cast<float>(i), {kParkedCar}));
  std::vector<const NeighbourImage*> images;
  for (size_t i = 0; i < scans.size(); ++i) images.push_back(&store.image(store.hold(i, scans[i])));
  store.dropBefore(2);
  EXPECT_FALSE(store.find(0));
  EXPECT_FALSE(store.find(1));
  ASSERT_TRUE(store.find(2));
  EXPECT_EQ(store.entries().size(), 3u);
  // The next image comes from an evicted entry's buffers, filled with the new scan.
  const NeighbourImage& recycled = store.image(store.hold(7, scans[0]));
  EXPECT_TRUE(&recycled == images[0] || &recycled == images[1]);
  EXPECT_EQ(&recycled.scan(), &store.find(7)->scan);
  store.clear();
  EXPECT_TRUE(store.entries().empty());
}

TEST(LidarMotionSegmenter, TrustsNoKeptScanByItsFrameIndexAlone) {
  // Sequence A is an empty road; sequence B has a car parked at 14-18 m. After A's frame 5 the
  // segmenter keeps A's frames 4-6. B's frame 6 must be judged against B's own frames 5 and 7:
  // against A's frame 5 the parked car would look like one that arrived.
  const auto scan = [](bool with_car, int i) {
    return castScan(static_cast<float>(i), with_car ? std::vector<Box>{kParkedCar} : std::vector<Box>{});
  };
  const auto context = [](const std::vector<PointCloud>& s, size_t t) {
    SegmentationContext ctx;
    ctx.scan = &s[1], ctx.previous_scan = &s[0], ctx.next_scan = &s[2];
    ctx.frame = t;
    ctx.T_world_t = poseAt(static_cast<float>(t));
    ctx.T_t_tm1 = poseAt(static_cast<float>(t)).inverse() * poseAt(static_cast<float>(t) - 1.f);
    ctx.T_t_t1 = poseAt(static_cast<float>(t)).inverse() * poseAt(static_cast<float>(t) + 1.f);
    return ctx;
  };
  const std::vector<PointCloud> a = {scan(false, 4), scan(false, 5), scan(false, 6)};
  const std::vector<PointCloud> b = {scan(true, 5), scan(true, 6), scan(true, 7)};
  LidarMotionSegmenterConfig config;
  config.refine_poses = LidarMotionSegmenterConfig::Refine::kNever;
  LidarMotionSegmenter reused(config), fresh(config);
  reused.segment(cv::Mat(), cv::Mat(), context(a, 5));
  const InstanceMasks m = reused.segment(cv::Mat(), cv::Mat(), context(b, 6));
  EXPECT_EQ(m.moving_points, fresh.segment(cv::Mat(), cv::Mat(), context(b, 6)).moving_points);
  EXPECT_EQ(std::count(m.moving_points.begin(), m.moving_points.end(), 1), 0);

  // The check has teeth: B's frame 6 between A's frames is a car that arrived.
  SegmentationContext mixed = context(a, 6);
  mixed.scan = &b[1];
  LidarMotionSegmenter other(config);
  const InstanceMasks arrived = other.segment(cv::Mat(), cv::Mat(), mixed);
  EXPECT_GT(std::count(arrived.moving_points.begin(), arrived.moving_points.end(), 1), 100);
}

}  // namespace
}  // namespace riw::lidar_motion
