// The lidar-motion segmenter on constructed scenes (the box caster): per-point flags and image
// masks of a car that drives away, nothing for a parked one, the context it requires, its
// options; scan-to-scan ICP recovering a known motion; autolabel's far neighbours finding a car
// too slow for two scans.
#include <riw/core/error.hpp>
#include <riw/lidar_motion/autolabel.hpp>
#include <riw/lidar_motion/lidar_motion_segmenter.hpp>
#include <riw/lidar_motion/scan_alignment.hpp>

#include <gtest/gtest.h>

#include <optional>

#include "slam/box_scene.hpp"
#include "forward_camera.hpp"
#include "test_support.hpp"

namespace riw::lidar_motion {
namespace {

using slam::box_scene::Box;
using slam::box_scene::castScan;
using slam::box_scene::poseAt;

const Box kCarAt8{{8.f, -1.f, 0.f}, {12.f, 1.f, 1.5f}};
const Eigen::Vector3f kSensorHeight(0.f, 0.f, 1.73f);

/// The camera of the 640 x 240 test images (f = 300 px).
KittiCalibration forwardCamera() { return ::riw::test::forwardCamera(300, 320, 120); }

bool onBox(const Eigen::Vector3f& p_sensor, const Box& b) { return b.contains(p_sensor + kSensorHeight, 0.05f); }

LidarMotionSegmenterConfig exactPoses() {
  LidarMotionSegmenterConfig c;
  c.refine_poses = LidarMotionSegmenterConfig::Refine::kNever;
  return c;
}

TEST(LidarMotionSegmenter, FlagsTheCarThatDroveAwayAndMasksItInTheImage) {
  const PointCloud t = castScan(0.f, {kCarAt8});
  const PointCloud t1 = castScan(1.f, {Box{{11.f, -1.f, 0.f}, {15.f, 1.f, 1.5f}}});
  const KittiCalibration calib = forwardCamera();
  SegmentationContext ctx;
  ctx.scan = &t;
  ctx.calib = &calib;
  ctx.next_scan = &t1;
  ctx.T_t_t1 = poseAt(0.f).inverse() * poseAt(1.f);
  LidarMotionSegmenter segmenter(exactPoses());
  const cv::Mat image(240, 640, CV_8UC3, cv::Scalar::all(0));
  const InstanceMasks m = segmenter.segment(image, image, ctx);
  ASSERT_EQ(m.moving_points.size(), t.size());
  size_t flagged = 0, flagged_on_car = 0, car = 0, car_in_mask = 0, off_car_in_mask = 0;
  const auto pixel = [&](const Eigen::Vector3f& p) -> std::optional<cv::Point> {
    const auto uv = calib.projectVelodyne(2, p.cast<double>());
    if (!uv) return std::nullopt;
    const cv::Point px(static_cast<int>(std::lround((*uv)(0))), static_cast<int>(std::lround((*uv)(1))));
    if (px.x < 0 || px.y < 0 || px.x >= 640 || px.y >= 240) return std::nullopt;
    return px;
  };
  cv::Rect silhouette;  // of the car's points in the image
  for (size_t i = 0; i < t.size(); ++i)
    if (const auto px = pixel(t.xyz[i]); px && onBox(t.xyz[i], kCarAt8))
      silhouette = silhouette.area() ? (silhouette | cv::Rect(*px, cv::Size(1, 1))) : cv::Rect(*px, cv::Size(1, 1));
  const cv::Rect near_car(silhouette.x - 6, silhouette.y - 6, silhouette.width + 12, silhouette.height + 12);
  for (size_t i = 0; i < t.size(); ++i) {
    const bool on_car = onBox(t.xyz[i], kCarAt8);
    flagged += m.moving_points[i];
    flagged_on_car += m.moving_points[i] && on_car;
    const auto px = pixel(t.xyz[i]);
    if (!px) continue;
    const bool masked = m.ids.at<uint16_t>(*px) > 0;
    // The car's points above the ground classifier's reach (0.3 m) are in its mask.
    if (on_car && t.xyz[i].z() > -1.43f) car += 1, car_in_mask += masked;
    // The mask stays within a few pixels of the car's silhouette (discs and closing).
    if (!near_car.contains(*px)) off_car_in_mask += masked;
  }
  EXPECT_EQ(flagged_on_car, flagged);
  EXPECT_GT(flagged, 100u);
  ASSERT_EQ(m.scores.size(), 1u);
  EXPECT_GT(car_in_mask, car * 9 / 10);
  EXPECT_EQ(off_car_in_mask, 0u);
}

TEST(LidarMotionSegmenter, LeavesAParkedCarAlone) {
  const PointCloud t = castScan(0.f, {kCarAt8});
  const PointCloud t1 = castScan(1.f, {kCarAt8});
  const PointCloud tm1 = castScan(-1.f, {kCarAt8});
  const KittiCalibration calib = forwardCamera();
  SegmentationContext ctx;
  ctx.scan = &t;
  ctx.calib = &calib;
  ctx.next_scan = &t1;
  ctx.previous_scan = &tm1;
  ctx.T_t_t1 = poseAt(0.f).inverse() * poseAt(1.f);
  ctx.T_t_tm1 = poseAt(0.f).inverse() * poseAt(-1.f);
  LidarMotionSegmenter segmenter(exactPoses());
  const InstanceMasks m = segmenter.segment(cv::Mat(240, 640, CV_8UC3, cv::Scalar::all(0)), cv::Mat(), ctx);
  EXPECT_FALSE(m.hasMovingPoints());
  EXPECT_TRUE(m.scores.empty());
  EXPECT_EQ(cv::countNonZero(m.ids), 0);
}

TEST(LidarMotionSegmenter, ALaterScanFindsACarTooSlowForTheNextOne) {
  // The car drives away 0.35 m per frame, the ego car drives 1 m: frame t+1 sees it 0.35 m on,
  // within the see-through margin (0.5 m); frame t+2 (the pipeline's segmentation_lookahead 2)
  // sees 0.7 m through where it was.
  const auto car_at = [](float frame) {
    const float x = 12.f + 0.35f * frame;
    return Box{{x, -1.f, 0.f}, {x + 4.f, 1.f, 1.5f}};
  };
  const PointCloud t = castScan(0.f, {car_at(0.f)});
  const PointCloud t1 = castScan(1.f, {car_at(1.f)});
  const PointCloud t2 = castScan(2.f, {car_at(2.f)});
  SegmentationContext ctx;
  ctx.scan = &t;
  ctx.next_scan = &t1;
  ctx.T_t_t1 = poseAt(0.f).inverse() * poseAt(1.f);
  ctx.frame = 0;
  LidarMotionSegmenterConfig config = exactPoses();
  config.track_frames = 0;
  const auto flagged = [&](const SegmentationContext& c) {
    LidarMotionSegmenter segmenter(config);
    const InstanceMasks m = segmenter.segment(cv::Mat(), cv::Mat(), c);
    size_t n = 0, on_car = 0;
    for (size_t i = 0; i < t.size(); ++i) {
      n += m.moving_points[i];
      on_car += m.moving_points[i] && onBox(t.xyz[i], car_at(0.f));
    }
    return std::make_pair(n, on_car);
  };
  EXPECT_EQ(flagged(ctx).first, 0u);
  ctx.later_scans = {&t2};
  ctx.T_t_later = {poseAt(0.f).inverse() * poseAt(2.f)};
  const auto [n, on_car] = flagged(ctx);
  EXPECT_GT(on_car, 100u);
  EXPECT_EQ(on_car, n);
  // Without the caller's pose of t+2 it follows at t -> t+1's velocity (exact here).
  ctx.T_t_later.clear();
  EXPECT_EQ(flagged(ctx).second, on_car);
}

TEST(LidarMotionSegmenter, SaysWhatItNeedsAndRejectsAContextWithout) {
  LidarMotionSegmenter segmenter;
  EXPECT_TRUE(segmenter.needs().neighbour_scans);
  const PointCloud t = castScan(0.f, {kCarAt8});
  SegmentationContext ctx;
  EXPECT_NE(test::errorOf([&] { segmenter.segment(cv::Mat(), cv::Mat(), ctx); }).find("no scan of frame t"),
            std::string::npos);
  ctx.scan = &t;
  EXPECT_NE(test::errorOf([&] { segmenter.segment(cv::Mat(), cv::Mat(), ctx); }).find("neither neighbour scan"),
            std::string::npos);
}

TEST(LidarMotionSegmenter, ParsesItsOptions) {
  const LidarMotionSegmenterConfig c =
      lidarMotionConfigFromOptions({{"refine_poses", "always"}, {"max_range", "30"}, {"min_flagged_points", "4"},
                                    {"image_masks", "false"}, {"model", "ignored.pt"}});
  EXPECT_FALSE(c.image_masks);
  EXPECT_EQ(c.refine_poses, LidarMotionSegmenterConfig::Refine::kAlways);
  EXPECT_DOUBLE_EQ(c.motion.max_range, 30.0);
  EXPECT_EQ(c.motion.min_flagged_points, 4u);
  EXPECT_NE(test::errorOf([] { lidarMotionConfigFromOptions({{"refine_poses", "maybe"}}); }).find("auto, always or never"),
            std::string::npos);
  EXPECT_NE(test::errorOf([] { lidarMotionConfigFromOptions({{"max_range", "far"}}); }).find("not a number"),
            std::string::npos);
  EXPECT_NE(test::errorOf([] { lidarMotionConfigFromOptions({{"min_flagged_points", "2.5"}}); }).find("not a count"),
            std::string::npos);
  SegmenterRegistry registry;
  registerSegmenters(registry);
  EXPECT_EQ(registry.create("lidar-motion")->name(), "lidar-motion");
}

TEST(ScanAlignment, RecoversAKnownMotionFromAFarStart) {
  const PointCloud target = castScan(0.f, slam::box_scene::street());
  const PointCloud source = castScan(1.2f, slam::box_scene::street());
  const SE3 truth = poseAt(0.f).inverse() * poseAt(1.2f);  // 1.2 m forward
  const SE3 start(Eigen::Quaterniond(Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitZ())), Eigen::Vector3d(0.5, 0.3, 0.0));
  const ScanAlignment a = alignScans(source, target, start);
  ASSERT_TRUE(a.ok);
  const SE3 error = truth.inverse() * a.T_target_source;
  EXPECT_LT(error.translation().norm(), 0.03);
  EXPECT_LT(so3Log(error.rotation()).norm(), 0.003);
  EXPECT_LT(a.rms_residual, 0.05);
  // Without enough points it says so and returns the start.
  const ScanAlignment none = alignScans(PointCloud(), target, start);
  EXPECT_FALSE(none.ok);
  EXPECT_LT((none.T_target_source.translation() - start.translation()).norm(), 1e-12);
}

TEST(LidarMotionSegmenter, EstimatesTheMotionItselfWhenTheContextHasNoPoses) {
  std::vector<Box> moved = slam::box_scene::street(), parked = slam::box_scene::street();
  parked.push_back(kCarAt8);
  moved.push_back(Box{{12.f, -1.f, 0.f}, {16.f, 1.f, 1.5f}});  // drove 4 m while the ego drove 1.2 m
  const PointCloud t = castScan(0.f, parked);
  const PointCloud t1 = castScan(1.2f, moved);
  SegmentationContext ctx;
  ctx.scan = &t;
  ctx.next_scan = &t1;
  LidarMotionSegmenter segmenter;  // refines from its own starts
  const InstanceMasks m = segmenter.segment(cv::Mat(), cv::Mat(), ctx);
  size_t flagged = 0, on_car = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    flagged += m.moving_points[i];
    on_car += m.moving_points[i] && onBox(t.xyz[i], kCarAt8);
  }
  EXPECT_GT(flagged, 100u);
  EXPECT_EQ(on_car, flagged);
}

TEST(Autolabel, FarNeighboursFindACarTooSlowForTwoScans) {
  // The ego car drives 1 m per frame; a car ahead creeps 0.2 m per frame, less than the
  // see-through margin between two scans, but 2.4 m over 12 frames.
  constexpr size_t kFrames = 25, kT = 12;
  std::vector<PointCloud> scans;
  std::vector<SE3> poses;
  const auto car_at = [](size_t i) {
    const float x = 20.f + 0.2f * static_cast<float>(i);
    return Box{{x, -1.f, 0.f}, {x + 4.f, 1.f, 1.5f}};
  };
  for (size_t i = 0; i < kFrames; ++i) {
    scans.push_back(castScan(static_cast<float>(i), {car_at(i)}));
    poses.push_back(SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(static_cast<double>(i), 0, 0)));
  }
  // castScan's points are relative to the sensor at (x, 0, 1.73): poses differ by x only.
  const auto scan = [&](size_t i) -> const PointCloud& { return scans.at(i); };
  AutolabelConfig two_scans;
  two_scans.offsets = {1};
  two_scans.motion = ScanMotionConfig{};
  const ScanMotion online = labelFrame(kT, kFrames, scan, poses, two_scans);
  const ScanMotion offline = labelFrame(kT, kFrames, scan, poses);
  size_t online_flagged = 0, offline_flagged = 0, offline_on_car = 0;
  const Box car = car_at(kT);
  for (size_t i = 0; i < scans[kT].size(); ++i) {
    online_flagged += online.moving[i];
    offline_flagged += offline.moving[i];
    const Eigen::Vector3f world = scans[kT].xyz[i] + Eigen::Vector3f(static_cast<float>(kT), 0.f, 1.73f);
    offline_on_car += offline.moving[i] && car.contains(world, 0.05f);
  }
  EXPECT_EQ(online_flagged, 0u);
  EXPECT_GT(offline_flagged, 50u);
  EXPECT_EQ(offline_on_car, offline_flagged);
  EXPECT_EQ(framesUsedBy(1, kFrames, AutolabelConfig{}), (std::vector<size_t>{0, 1, 2, 3, 4, 6, 9, 13}));
  EXPECT_NE(test::errorOf([&] { labelFrame(0, kFrames, scan, {}, AutolabelConfig{}); }).find("0 poses for 25 frames"),
            std::string::npos);
}

}  // namespace
}  // namespace riw::lidar_motion
