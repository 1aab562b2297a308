// Direct tracking on real KITTI (kitti-mini 07 urban, 01 highway): frame i+1 against keyframe
// i with LiDAR depth from scan i, compared with the ground-truth relative motion of camera 2.
#include "test_support.hpp"
#include "visual_scene.hpp"

#include <riw/datasets/kitti_sequence.hpp>
#include <riw/slam/visual/direct_tracker.hpp>
#include <riw/slam/visual/keyframe_selector.hpp>

#include <gtest/gtest.h>
#include <ctime>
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
  what.labels = false;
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

// Tracks every frame i+1 against keyframe i (depth of scan i) from the constant-velocity guess.
PairErrors trackPairs(const SequenceData& d, const DirectTrackerConfig& cfg) {
  PairErrors e;
  double cpu_ms = 0;
  DirectTracker tracker = DirectTracker::forKitti(d.calib, d.frames[0].image.size(), cfg);
  for (size_t i = 0; i + 1 < d.frames.size(); ++i) {
    tracker.setKeyframe(d.frames[i].image, d.frames[i].scan, {}, d.T_world_cam2[i]);
    timespec t0, t1;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t0);
    const TrackingResult r = tracker.track(d.frames[i + 1].image);
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t1);
    cpu_ms += (t1.tv_sec - t0.tv_sec) * 1e3 + (t1.tv_nsec - t0.tv_nsec) * 1e-6;
    const SE3 truth = d.T_world_cam2[i + 1].inverse() * d.T_world_cam2[i];
    const auto err = poseError(r.T_cur_kf, truth);
    if (getenv("RIW_VERBOSE")) std::printf("  %zu->%zu: t_err %.4f m (motion %.3f m)  r_err %.4f deg  inliers %zu/%zu  vis %.2f  rms %.2f  it %d  ok %d  %.1f ms\n",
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
  std::printf("  mean t %.4f m max %.4f m (w/o first %.4f), mean r %.4f deg max %.4f deg, cpu %.2f ms/frame\n", e.mean_t, e.max_t,
              (e.mean_t * e.t.size() - e.t[0]) / (e.t.size() - 1), e.mean_r, e.max_r, cpu_ms / e.t.size());
  return e;
}

TEST(VisualKitti, TracksSequence07AgainstGroundTruth) {
  // Urban, 9-16 cm per frame. Measured: mean 4.3 mm, max 5.0 mm; mean 0.008 deg, max 0.017 deg.
  RIW_REQUIRE_SHARED_DATA();
  const PairErrors e = trackPairs(load("07"), {});
  EXPECT_LT(e.mean_t, 0.007);
  EXPECT_LT(e.max_t, 0.01);
  EXPECT_LT(e.max_r, 0.05);
}

TEST(VisualKitti, TracksSequence01AgainstGroundTruth) {
  // Highway, 1 m per frame; the first pair starts from identity (no velocity yet), the 5-level
  // pyramid still converges. Measured: mean 1.19 cm, max 1.42 cm; mean 0.047 deg, max 0.079.
  RIW_REQUIRE_SHARED_DATA();
  const PairErrors e = trackPairs(load("01"), {});
  EXPECT_LT(e.mean_t, 0.02);
  EXPECT_LT(e.max_t, 0.025);
  EXPECT_LT(e.max_r, 0.15);
}

TEST(VisualKitti, SlidingWindowOnRealKeyframes) {
  // Keyframes 3, 5, 7 with ground-truth poses (as LiDAR mapping would refine them), frame 8
  // tracked against keyframe 7, then refined against all three.
  RIW_REQUIRE_SHARED_DATA();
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
    EXPECT_LT(e_w.translation, std::string(seq) == "07" ? 0.01 : 0.03);
  }
}

TEST(VisualKitti, OdometryWithKeyframeSelectionOn07) {
  // The pipeline's use: only frame 0's pose is given; keyframes by the selector, each at its
  // tracked pose; the drift after 9 frames (1.08 m travelled) is compared with the truth.
  RIW_REQUIRE_SHARED_DATA();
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
  EXPECT_LT(drift.translation, 0.03);
}

}  // namespace
}  // namespace riw::visual
