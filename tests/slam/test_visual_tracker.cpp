// The DirectTracker facade on a rendered sequence, the constant-velocity model, keyframe
// selection, configuration loading and bad input.
#include "visual_scene.hpp"

#include <riw/core/error.hpp>
#include <riw/slam/visual/direct_tracker.hpp>
#include <riw/slam/visual/keyframe_selector.hpp>

#include <gtest/gtest.h>

namespace riw::visual {
namespace {

using scene::poseError;

SE3 pose(double tx, double tz, double yaw_deg) {
  return SE3(so3Exp(Eigen::Vector3d(0, yaw_deg * M_PI / 180.0, 0)), Eigen::Vector3d(tx, 0, tz));
}

TEST(VisualMotionModel, RepeatsTheLastMotion) {
  ConstantVelocityModel m;
  EXPECT_TRUE(m.empty());
  EXPECT_LT(poseError(m.predict(), SE3()).translation, 1e-12);
  const SE3 a = pose(0, 0, 0), b = pose(0.1, 1.0, 2.0);
  m.update(a);
  EXPECT_LT(poseError(m.predict(), a).translation, 1e-12);  // one pose: stay
  m.update(b);
  const SE3 expected = b * (a.inverse() * b);
  EXPECT_LT(poseError(m.predict(), expected).translation, 1e-12);
  EXPECT_LT(poseError(m.predict(), expected).rotation_deg, 1e-9);
  // Correcting the newest pose changes the velocity with it.
  const SE3 c = pose(0.1, 1.2, 2.0);
  m.correctLatest(c);
  EXPECT_LT(poseError(m.predict(), c * (a.inverse() * c)).translation, 1e-12);
  // A world-frame correction moves the poses, not the velocity.
  const SE3 shift = pose(1.0, 0, 10.0);
  const SE3 velocity = m.velocity();
  m.transform(shift);
  EXPECT_LT(poseError(m.predict(), shift * c * velocity).translation, 1e-12);
  EXPECT_LT(poseError(m.velocity(), velocity).translation, 1e-12);
  m.reset();
  EXPECT_TRUE(m.empty());
}

TEST(VisualTracker, TracksARenderedSequenceWithTheConstantVelocityGuess) {
  // Forward 0.2 m and 1 deg of yaw per frame; keyframe 0, frames 1..3 tracked against it
  // with no guess from the caller, then a new keyframe at frame 3 and frame 4 against it.
  const PinholeCamera cam = scene::testCamera();
  DirectTrackerConfig cfg;
  cfg.pyramid_levels = 4;
  DirectTracker tracker(cam, SE3(), cfg);
  std::vector<SE3> truth;
  for (int i = 0; i <= 4; ++i) truth.push_back(pose(0.02 * i, 0.2 * i, 1.0 * i));
  const scene::Rendered f0 = scene::render(truth[0]);
  tracker.setKeyframe(f0.image, scene::sparsifyRows(f0.depth, 3));
  EXPECT_EQ(tracker.keyframe().id, 0u);
  scene::Rendered f3;
  for (int i = 1; i <= 3; ++i) {
    const scene::Rendered f = scene::render(truth[i]);
    const TrackingResult r = tracker.track(f.image);
    const auto e = poseError(r.T_world_cur, truth[i]);
    std::printf("frame %d: t_err %.5f m r_err %.5f deg inliers %zu visible %.3f %.1f ms\n", i, e.translation,
                e.rotation_deg, r.stats.inliers, r.stats.visible_ratio, r.time_ms);
    EXPECT_TRUE(r.ok);
    EXPECT_LT(e.translation, 0.003);
    EXPECT_LT(e.rotation_deg, 0.02);
    EXPECT_LT(poseError(r.T_cur_kf, truth[i].inverse() * truth[0]).translation, 0.003);
    if (i == 3) f3 = f;
  }
  // Keyframe 1 = frame 3 at its tracked pose (the default); the window holds both.
  tracker.setKeyframe(f3.image, scene::sparsifyRows(f3.depth, 3));
  EXPECT_EQ(tracker.keyframe().id, 1u);
  EXPECT_EQ(tracker.window().size(), 2u);
  const scene::Rendered f4 = scene::render(truth[4]);
  const TrackingResult r4 = tracker.track(f4.image);
  EXPECT_EQ(r4.keyframe_id, 1u);
  EXPECT_LT(poseError(r4.T_world_cur, truth[4]).translation, 0.005);
  const WindowRefinement w = tracker.refineWithWindow(r4.T_world_cur);
  EXPECT_TRUE(w.ok);
  EXPECT_LT(poseError(w.T_world_cur, truth[4]).translation, 0.005);
  // A pose update of a window keyframe (e.g. from LiDAR mapping).
  EXPECT_TRUE(tracker.setKeyframePose(0, truth[0]));
  EXPECT_FALSE(tracker.setKeyframePose(7, truth[0]));
}

TEST(VisualTracker, KeepsThePredictionWhenAnEstimateJumpsAwayFromIt) {
  // Frames 1-2 move 0.2 m each; frame 3 is rendered 0.6 m beyond the constant-velocity
  // prediction (as a lead car moving with us pulls the estimate): with the 0.3 m gate the
  // estimate is rejected and the prediction kept; without the gate alignment finds frame 3.
  const PinholeCamera cam = scene::testCamera();
  std::vector<SE3> truth;
  for (int i = 0; i <= 2; ++i) truth.push_back(pose(0, 0.2 * i, 0));
  const SE3 jumped = pose(0, 0.6 + 0.6, 0), predicted = pose(0, 0.6, 0);
  for (const double gate : {0.3, 100.0}) {
    DirectTrackerConfig cfg;
    cfg.pyramid_levels = 4;
    cfg.max_prediction_deviation_m = gate;
    DirectTracker tracker(cam, SE3(), cfg);
    const scene::Rendered f0 = scene::render(truth[0]);
    tracker.setKeyframe(f0.image, scene::sparsifyRows(f0.depth, 3));
    for (int i = 1; i <= 2; ++i) ASSERT_TRUE(tracker.track(scene::render(truth[i]).image).ok);
    const TrackingResult r = tracker.track(scene::render(jumped).image);
    if (gate < 1) {
      EXPECT_FALSE(r.ok);
      EXPECT_NE(r.failure.find("off the prediction"), std::string::npos) << r.failure;
      EXPECT_LT(poseError(r.T_world_cur, predicted).translation, 0.01);
      // The motion model goes on from the prediction: the next guess is 0.2 m further.
      EXPECT_LT(poseError(tracker.motionModel().predict(), pose(0, 0.8, 0)).translation, 0.01);
    } else {
      EXPECT_TRUE(r.ok) << r.failure;
      EXPECT_LT(poseError(r.T_world_cur, jumped).translation, 0.01);
    }
  }
}

TEST(VisualTracker, LateKeyframesAndWorldCorrectionsLeaveTheVelocityAlone) {
  const PinholeCamera cam = scene::testCamera();
  DirectTracker tracker(cam, SE3(), {});
  const scene::Rendered f0 = scene::render(pose(0, 0, 0)), f1 = scene::render(pose(0, 0.2, 0));
  tracker.setKeyframe(f0.image, scene::sparsifyRows(f0.depth, 3));
  ASSERT_TRUE(tracker.track(f1.image).ok);
  ASSERT_TRUE(tracker.track(scene::render(pose(0, 0.4, 0)).image).ok);
  const SE3 before = tracker.motionModel().predict();
  EXPECT_LT(poseError(before, pose(0, 0.6, 0)).translation, 0.01);
  // A keyframe of frame 1 that arrives late becomes the reference, the prediction stays.
  PointCloud no_scan;
  const Keyframe& late = tracker.addKeyframe(f1.image, no_scan, {}, pose(0, 0.2, 0));
  EXPECT_EQ(late.id, 1u);
  EXPECT_EQ(tracker.keyframe().id, 1u);
  EXPECT_LT(poseError(tracker.motionModel().predict(), before).translation, 1e-12);
  // A world correction (the keyframe moved 5 cm sideways after LiDAR refinement) moves the
  // prediction by the same correction and keeps the 0.2 m velocity.
  const SE3 correction = pose(0.05, 0, 0);
  tracker.correctWorld(correction);
  EXPECT_LT(poseError(tracker.motionModel().predict(), correction * before).translation, 1e-12);
  EXPECT_LT(poseError(tracker.motionModel().velocity(), pose(0, 0.2, 0)).translation, 0.01);
  tracker.setMotion(pose(0, 1.0, 0), pose(0, 1.5, 0));
  EXPECT_LT(poseError(tracker.motionModel().predict(), pose(0, 2.0, 0)).translation, 1e-12);
}

TEST(VisualTracker, RejectsBadInput) {
  const PinholeCamera cam = scene::testCamera();
  DirectTracker tracker(cam, SE3());
  const cv::Mat img(cam.height, cam.width, CV_8U, cv::Scalar(100));
  EXPECT_FALSE(tracker.hasKeyframe());
  EXPECT_THROW(tracker.track(img), Error);                    // no keyframe
  EXPECT_THROW(tracker.keyframe(), Error);
  const cv::Mat depth(cam.height, cam.width, CV_32F, cv::Scalar(5));
  EXPECT_THROW(tracker.setKeyframe(cv::Mat(10, 10, CV_8U, cv::Scalar(0)), depth), Error);  // wrong size
  EXPECT_THROW(tracker.setKeyframe(img, cv::Mat(10, 10, CV_32F, cv::Scalar(1))), Error);   // depth size
  tracker.setKeyframe(img, depth);  // textureless: no points, but valid input
  EXPECT_EQ(tracker.keyframe().points.size(), 0u);
  EXPECT_THROW(tracker.refineWithWindow(SE3()), Error);  // nothing tracked yet
  const TrackingResult r = tracker.track(img);
  EXPECT_FALSE(r.ok);  // no points: tracking fails, without crashing
  PinholeCamera no_size = cam;
  no_size.width = 0;
  EXPECT_THROW(DirectTracker(no_size, SE3()), Error);
}

TrackingResult tracked(double visible, size_t inliers, size_t visible_points, const SE3& T_cur_kf, bool ok = true) {
  TrackingResult r;
  r.ok = ok;
  r.stats.visible_ratio = visible;
  r.stats.inliers = inliers;
  r.stats.visible = visible_points;
  r.T_cur_kf = T_cur_kf;
  return r;
}

TEST(VisualKeyframeSelector, DecidesByIntervalVisibilityInliersAndMotion) {
  KeyframeSelectorConfig c;
  c.max_interval = 5;
  c.min_visible_ratio = 0.7;
  c.min_inlier_ratio = 0.4;
  c.max_translation = 2.0;
  c.max_rotation_deg = 10.0;
  const SE3 small = pose(0.1, 0.5, 1.0);
  EXPECT_FALSE(decideKeyframe(c, 1, tracked(0.9, 800, 1000, small)).insert);
  EXPECT_EQ(decideKeyframe(c, 5, tracked(0.9, 800, 1000, small)).reason, KeyframeReason::kInterval);
  EXPECT_EQ(decideKeyframe(c, 2, tracked(0.65, 800, 1000, small)).reason, KeyframeReason::kVisibility);
  EXPECT_EQ(decideKeyframe(c, 2, tracked(0.9, 300, 1000, small)).reason, KeyframeReason::kInliers);
  EXPECT_EQ(decideKeyframe(c, 2, tracked(0.9, 800, 1000, pose(0, 2.5, 0))).reason, KeyframeReason::kTranslation);
  EXPECT_EQ(decideKeyframe(c, 2, tracked(0.9, 800, 1000, pose(0, 0.5, 12))).reason, KeyframeReason::kRotation);
  EXPECT_EQ(decideKeyframe(c, 2, tracked(0.9, 800, 1000, small, false)).reason, KeyframeReason::kTrackingFailed);
  // min_motion_interval 2: motion alone waits for the second frame, the quality triggers do not.
  c.min_motion_interval = 2;
  EXPECT_FALSE(decideKeyframe(c, 1, tracked(0.9, 800, 1000, pose(0, 2.5, 0))).insert);
  EXPECT_FALSE(decideKeyframe(c, 1, tracked(0.9, 800, 1000, pose(0, 0.5, 12))).insert);
  EXPECT_EQ(decideKeyframe(c, 1, tracked(0.65, 800, 1000, pose(0, 2.5, 0))).reason, KeyframeReason::kVisibility);
  EXPECT_EQ(decideKeyframe(c, 1, tracked(0.9, 800, 1000, small, false)).reason, KeyframeReason::kTrackingFailed);
  EXPECT_EQ(decideKeyframe(c, 2, tracked(0.9, 800, 1000, pose(0, 2.5, 0))).reason, KeyframeReason::kTranslation);
  EXPECT_EQ(keyframeReasonName(KeyframeReason::kVisibility), "visibility");

  KeyframeSelector sel(c);
  int inserted_at = -1;
  for (int i = 1; i <= 7; ++i)
    if (sel.decide(tracked(0.9, 800, 1000, small)).insert && inserted_at < 0) inserted_at = i;
  EXPECT_EQ(inserted_at, 5);
  EXPECT_EQ(sel.framesSinceKeyframe(), 2);
  sel.keyframeInserted();
  EXPECT_EQ(sel.framesSinceKeyframe(), 0);
}

TEST(VisualConfig, LoadsFromYamlAndRejectsUnknownKeys) {
  ConfigReader reader = ConfigReader::fromString(R"(
visual:
  pyramid_levels: 4
  window_size: 5
  depth: {min_depth: 2.0, max_depth: 60.0}
  selection: {cell_size: 16, points_per_cell: 3, min_gradient: 10.0}
  alignment: {loss: t, t_dof: 4.0, max_iterations: [5, 6, 7], estimate_affine: false}
keyframes: {max_interval: 11, min_visible_ratio: 0.6}
)");
  DirectTrackerConfig cfg;
  ConfigReader v = reader.section("visual");
  cfg.read(v);
  KeyframeSelectorConfig kcfg;
  ConfigReader k = reader.section("keyframes");
  kcfg.read(k);
  reader.finish();
  EXPECT_EQ(cfg.pyramid_levels, 4);
  EXPECT_EQ(cfg.window_size, 5);
  EXPECT_DOUBLE_EQ(cfg.depth.min_depth, 2.0);
  EXPECT_EQ(cfg.selection.cell_size, 16);
  EXPECT_EQ(cfg.selection.points_per_cell, 3);
  EXPECT_EQ(cfg.alignment.loss, RobustLoss::kTDistribution);
  EXPECT_EQ(cfg.alignment.max_iterations, (std::vector<int>{5, 6, 7}));
  EXPECT_FALSE(cfg.alignment.estimate_affine);
  EXPECT_EQ(cfg.selection.occlusion_radius, PointSelectionConfig{}.occlusion_radius);  // default kept
  EXPECT_EQ(kcfg.max_interval, 11);
  EXPECT_DOUBLE_EQ(kcfg.min_visible_ratio, 0.6);

  auto load = [](const std::string& yaml) {
    ConfigReader r = ConfigReader::fromString(yaml, "visual.yaml");
    DirectTrackerConfig c;
    c.read(r);
    r.finish();
  };
  EXPECT_THROW(load("selection: {cell_sise: 16}\n"), Error);     // typo: unknown key
  EXPECT_THROW(load("pyramid_levels: 0\n"), Error);              // out of range
  EXPECT_THROW(load("alignment: {loss: cauchy}\n"), Error);      // unknown loss
  EXPECT_THROW(load("depth: {min_depth: 5, max_depth: 2}\n"), Error);
  try {
    load("selection: {cell_sise: 16}\n");
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cell_sise"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace riw::visual
