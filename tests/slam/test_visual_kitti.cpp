// Direct tracking on real KITTI (kitti-mini 07 urban, 01 highway): frame i+1 against keyframe
// i with LiDAR depth from scan i, compared with the ground-truth relative motion of camera 2.
#include "test_support.hpp"
#include "visual_scene.hpp"

#include <riw/datasets/kitti_sequence.hpp>
#include <riw/slam/visual/direct_tracker.hpp>
#include <riw/slam/visual/keyframe_selector.hpp>

#include <gtest/gtest.h>
#include <ctime>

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

TEST(VisualKitti, Experiments) {
  RIW_REQUIRE_SHARED_DATA();
  if (!getenv("RIW_EXPERIMENT")) GTEST_SKIP();
  for (const char* seq : {"07", "01"}) {
    const SequenceData d = load(seq);
    auto run = [&](const char* name, DirectTrackerConfig cfg) {
      std::printf("%s %s\n", seq, name);
      trackPairs(d, cfg);
    };
    DirectTrackerConfig base;
    run("base", base);
    { auto c = base; c.pyramid_levels = 3; run("levels3", c); }
    { auto c = base; c.pyramid_levels = 4; run("levels4", c); }
    { auto c = base; c.alignment.max_point_stride = 1; run("stride1", c); }
    { auto c = base; c.alignment.max_point_stride = 16; run("stride16", c); }
    { auto c = base; c.alignment.convergence_eps = 2e-4; run("eps2e-4", c); }
    { auto c = base; c.selection.max_points = 1500; run("max1500", c); }
    { auto c = base; c.selection.cell_size = 32; run("cell32", c); }
    { auto c = base; c.alignment.loss = visual::RobustLoss::kTDistribution; run("tdist", c); }
  }
}

TEST(VisualKitti, TracksSequence07AgainstGroundTruth) {
  RIW_REQUIRE_SHARED_DATA();
  const SequenceData d = load("07");
  const PairErrors e = trackPairs(d, {});
  EXPECT_LT(e.mean_t, 0.03);
}

TEST(VisualKitti, TracksSequence01AgainstGroundTruth) {
  RIW_REQUIRE_SHARED_DATA();
  const SequenceData d = load("01");
  const PairErrors e = trackPairs(d, {});
  EXPECT_LT(e.mean_t, 0.1);
}

}  // namespace
}  // namespace riw::visual
