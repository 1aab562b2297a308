// Direct tracking on real KITTI (kitti-mini 07 urban, 01 highway): frame i+1 against keyframe
// i with LiDAR depth from scan i, compared with the ground-truth relative motion of camera 2.
#include "test_support.hpp"
#include "visual_scene.hpp"

#include <riw/datasets/kitti_sequence.hpp>
#include <riw/slam/visual/direct_tracker.hpp>
#include <riw/slam/visual/keyframe_selector.hpp>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <string>

namespace riw::visual {
namespace {

using scene::poseError;

struct SequenceData {
  KittiCalibration calib;
  std::vector<Frame> frames;
  std::vector<SE3> T_world_cam2;  // ground truth of camera 2
};

SequenceData load(const std::string& seq) {
  const KittiSequence s = KittiSequence::open(test::sharedData("kitti-mini/sequences/" + seq));
  SequenceData d;
  d.calib = s.calibration();
  FrameContent what;
  what.image = true;
  what.labels = true;  // moving-object labels for the exclusion-mask test
  const SE3 T_cam0_cam2 = d.calib.T_cam_cam0(2).inverse();
  for (size_t i = 0; i < s.size(); ++i) {
    d.frames.push_back(s.load(i, what));
    d.T_world_cam2.push_back(s.groundTruth()[i] * T_cam0_cam2);
  }
  return d;
}

struct PairErrors {
  std::vector<double> t, r;
  double mean_t = 0, max_t = 0, mean_r = 0, max_r = 0;
};

// Exclusion mask of frame i: SemanticKITTI moving points projected into image_2, dilated.
cv::Mat movingMask(const SequenceData& d, size_t i, int dilate_px) {
  const Frame& f = d.frames[i];
  cv::Mat mask(f.image.size(), CV_8U, cv::Scalar(0));
  if (!f.scan.hasLabels()) return mask;
  for (size_t k = 0; k < f.scan.size(); ++k) {
    if (!isMovingClass(labelClass(f.scan.label[k]))) continue;
    const auto uv = d.calib.projectVelodyne(2, f.scan.xyz[k].cast<double>());
    if (!uv) continue;
    const int u = static_cast<int>(std::lround(uv->x())), v = static_cast<int>(std::lround(uv->y()));
    if (u >= 0 && v >= 0 && u < mask.cols && v < mask.rows) mask.at<uint8_t>(v, u) = 255;
  }
  cv::dilate(mask, mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * dilate_px + 1, 2 * dilate_px + 1)));
  return mask;
}

// Tracks every frame i+1 against keyframe i (depth of scan i) from the constant-velocity guess.
PairErrors trackPairs(const SequenceData& d, const DirectTrackerConfig& cfg, bool mask_moving = false) {
  PairErrors e;
  DirectTracker tracker = DirectTracker::forKitti(d.calib, d.frames[0].image.size(), cfg);
  for (size_t i = 0; i + 1 < d.frames.size(); ++i) {
    const cv::Mat mask = mask_moving ? movingMask(d, i, 10) : cv::Mat();
    const Keyframe& kf = tracker.setKeyframe(d.frames[i].image, d.frames[i].scan, mask, d.T_world_cam2[i]);
    if (mask_moving) {
      for (const Eigen::Vector2f& uv : kf.points.uv) {
        EXPECT_EQ(mask.at<uint8_t>(static_cast<int>(uv.y()), static_cast<int>(uv.x())), 0) << "sampled on a moving car";
      }
    }
    const TrackingResult r = tracker.track(d.frames[i + 1].image);
    const SE3 truth = d.T_world_cam2[i + 1].inverse() * d.T_world_cam2[i];
    const auto err = poseError(r.T_cur_kf, truth);
    std::printf("  %zu->%zu: t_err %.4f m (motion %.3f m)  r_err %.4f deg  inliers %zu/%zu  vis %.2f  rms %.2f  it %d  ok %d  %.1f ms\n",
                i, i + 1, err.translation, truth.translation().norm(), err.rotation_deg, r.stats.inliers,
                r.stats.points, r.stats.visible_ratio, r.stats.rms_residual, r.iterations, r.ok, r.time_ms);
    e.t.push_back(err.translation);
    e.r.push_back(err.rotation_deg);
  }
  for (size_t i = 0; i < e.t.size(); ++i) {
    e.mean_t += e.t[i] / e.t.size();
    e.mean_r += e.r[i] / e.r.size();
    e.max_t = std::max(e.max_t, e.t[i]);
    e.max_r = std::max(e.max_r, e.r[i]);
  }
  std::printf("  mean t_err %.4f m, max %.4f m; mean r_err %.4f deg, max %.4f deg\n", e.mean_t, e.max_t, e.mean_r,
              e.max_r);
  return e;
}

// Most of the remaining error is a constant lateral offset per frame (camera x: +4 mm on 07,
// +8 mm on 01, whatever the motion's size, and unchanged when the scan is deskewed to the
// image time with the true velocity): at the level of the ground truth's own frame-to-frame
// accuracy (data README: ICP moves the GT motions by < 1 cm on 07, 1-4 cm on 01).
TEST(VisualKitti, TracksSequence07AgainstGroundTruth) {
  // Urban, 9-16 cm per frame. Measured: mean 4.4 mm, max 5.1 mm; mean 0.008 deg, max 0.017 deg.
  RIW_REQUIRE_DATA("kitti-mini/sequences", "kitti-mini/poses");
  const PairErrors e = trackPairs(load("07"), {});
  EXPECT_LT(e.mean_t, 0.007);
  EXPECT_LT(e.max_t, 0.01);
  EXPECT_LT(e.max_r, 0.05);
}

TEST(VisualKitti, TracksSequence01AgainstGroundTruth) {
  // Highway, 1 m per frame; the first pair starts from identity (no velocity yet), the 5-level
  // pyramid still converges. Measured: mean 1.16 cm, max 1.38 cm; mean 0.047 deg, max 0.079.
  RIW_REQUIRE_DATA("kitti-mini/sequences", "kitti-mini/poses");
  const PairErrors e = trackPairs(load("01"), {});
  EXPECT_LT(e.mean_t, 0.02);
  EXPECT_LT(e.max_t, 0.025);
  EXPECT_LT(e.max_r, 0.15);
}

TEST(VisualKitti, MovingCarMasksOn01) {
  // 01 has 6 moving cars; the dilated masks of their labelled LiDAR points keep the sampler off
  // them (checked per point in trackPairs). On these frames the cars are few and the robust
  // loss already copes, so the mask must simply not hurt.
  RIW_REQUIRE_DATA("kitti-mini/sequences", "kitti-mini/poses");
  const SequenceData d = load("01");
  int masked_pixels = 0;
  for (size_t i = 0; i + 1 < d.frames.size(); ++i) masked_pixels += cv::countNonZero(movingMask(d, i, 10));
  ASSERT_GT(masked_pixels, 1000);
  const PairErrors plain = trackPairs(d, {}), masked = trackPairs(d, {}, true);
  EXPECT_LT(masked.mean_t, plain.mean_t + 0.002);
  EXPECT_LT(masked.max_t, 0.025);
}

TEST(VisualKitti, SlidingWindowOnRealKeyframes) {
  // Keyframes 3, 5, 7 with ground-truth poses (as LiDAR mapping would refine them), frame 8
  // tracked against keyframe 7, then refined against all three.
  RIW_REQUIRE_DATA("kitti-mini/sequences", "kitti-mini/poses");
  for (const char* seq : {"07", "01"}) {
    const SequenceData d = load(seq);
    DirectTracker tracker = DirectTracker::forKitti(d.calib, d.frames[0].image.size());
    for (size_t i : {3, 5, 7}) tracker.setKeyframe(d.frames[i].image, d.frames[i].scan, {}, d.T_world_cam2[i]);
    const TrackingResult t = tracker.track(d.frames[8].image, d.T_world_cam2[7].inverse() * d.T_world_cam2[6]);
    const WindowRefinement w = tracker.refineWithWindow(t.T_world_cur);
    const auto e_t = poseError(t.T_world_cur, d.T_world_cam2[8]), e_w = poseError(w.T_world_cur, d.T_world_cam2[8]);
    std::printf("%s frame 8: tracked t_err %.4f m r_err %.4f deg | window t_err %.4f m r_err %.4f deg (%.1f ms)\n", seq,
                e_t.translation, e_t.rotation_deg, e_w.translation, e_w.rotation_deg, w.time_ms);
    ASSERT_TRUE(w.ok);
    ASSERT_EQ(w.per_keyframe.size(), 3u);
    for (const auto& s : w.per_keyframe) EXPECT_GT(s.inliers, 200u);
    // Measured 7.2 mm (07) and 11.8 mm (01), tracked alone 4.7 / 12.4 mm: the keyframes'
    // absolute GT poses carry the GT's own errors, so no gain shows here (the rendered test
    // shows the window's effect with exact poses).
    EXPECT_LT(e_w.translation, std::string(seq) == "07" ? 0.015 : 0.025);
    EXPECT_LT(e_w.rotation_deg, 0.15);
  }
}

TEST(VisualKitti, OdometryWithKeyframeSelectionOn07) {
  // The pipeline's use: only frame 0's pose is given; keyframes by the selector, each at its
  // tracked pose; the drift after 9 frames (1.08 m travelled) is compared with the truth.
  RIW_REQUIRE_DATA("kitti-mini/sequences", "kitti-mini/poses");
  const SequenceData d = load("07");
  DirectTracker tracker = DirectTracker::forKitti(d.calib, d.frames[0].image.size());
  KeyframeSelector selector;
  tracker.setKeyframe(d.frames[0].image, d.frames[0].scan, {}, d.T_world_cam2[0]);
  int keyframes = 1;
  SE3 last;
  for (size_t i = 1; i < d.frames.size(); ++i) {
    const TrackingResult r = tracker.track(d.frames[i].image);
    ASSERT_TRUE(r.ok) << "frame " << i;
    last = r.T_world_cur;
    const KeyframeDecision k = selector.decide(r);
    if (k.insert) {
      tracker.setKeyframe(d.frames[i].image, d.frames[i].scan);
      ++keyframes;
    }
  }
  const auto drift = poseError(last, d.T_world_cam2.back());
  const double travelled = (d.T_world_cam2.back().translation() - d.T_world_cam2.front().translation()).norm();
  std::printf("07: %d keyframes, drift after %.2f m: %.4f m (%.2f%%), %.4f deg\n", keyframes, travelled,
              drift.translation, 100 * drift.translation / travelled, drift.rotation_deg);
  EXPECT_GE(keyframes, 2);
  // Measured 3.4 cm (3.2 %): the ~4 mm per-frame lateral offset above, accumulated.
  EXPECT_LT(drift.translation, 0.045);
  EXPECT_LT(drift.rotation_deg, 0.2);
}

}  // namespace
}  // namespace riw::visual
