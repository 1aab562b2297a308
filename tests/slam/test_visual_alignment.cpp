// Direct photometric alignment on rendered pairs with exact depth: known motions recovered,
// affine brightness, robust losses, a Ceres solve of the same cost, visibility, window.
#include "visual_scene.hpp"

#include <riw/slam/visual/direct_alignment.hpp>
#include <riw/slam/visual/direct_tracker.hpp>
#include <riw/slam/visual/photometric_cost_ceres.hpp>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

namespace riw::visual {
namespace {

using scene::poseError;

SE3 motion(double tx, double ty, double tz, double rx_deg, double ry_deg, double rz_deg) {
  const double k = M_PI / 180.0;
  return SE3(so3Exp(Eigen::Vector3d(rx_deg * k, ry_deg * k, rz_deg * k)), Eigen::Vector3d(tx, ty, tz));
}

struct Pair {
  scene::Rendered kf, cur;
  SE3 T_cur_kf;  // truth
};

const Pair& renderedPair() {
  static const Pair pair = [] {
    Pair p;
    const SE3 T_world_cur = motion(0.12, -0.04, 0.35, 0.8, -1.5, 0.5);
    p.kf = scene::render(SE3());
    p.cur = scene::render(T_world_cur);
    p.T_cur_kf = T_world_cur.inverse();
    return p;
  }();
  return pair;
}

KeyframePoints keyframePoints(const scene::Rendered& kf, int levels, const PointSelectionConfig& sel = {}) {
  const ImagePyramid pyr(kf.image, levels);
  return makeKeyframePoints(pyr, scene::testCamera(), selectPoints(pyr, scene::sparsifyRows(kf.depth, 3), {}, sel));
}

TEST(VisualAlignment, RecoversKnownMotionOnRenderedPair) {
  const Pair& p = renderedPair();
  const KeyframePoints pts = keyframePoints(p.kf, 3);
  ASSERT_GT(pts.size(), 500u);
  const ImagePyramid cur(p.cur.image, 3);
  for (RobustLoss loss : {RobustLoss::kHuber, RobustLoss::kTDistribution}) {
    DirectAlignmentConfig cfg;
    cfg.loss = loss;
    const AlignmentResult r = alignDirect(cur, scene::testCamera(), {{&pts, SE3(), {}}}, SE3(), cfg);
    const auto e = poseError(r.T_cur_anchor, p.T_cur_kf);
    std::printf("[%s] t_err %.5f m  r_err %.5f deg  inliers %zu/%zu  rms %.3f  it %d\n", robustLossName(loss).c_str(),
                e.translation, e.rotation_deg, r.stats.inliers, r.stats.points, r.stats.rms_residual, r.iterations);
    EXPECT_TRUE(r.ok);
    EXPECT_LT(e.translation, 0.0015);  // measured 0.2 mm (Huber), 0.5 mm (t)
    EXPECT_LT(e.rotation_deg, 0.01);   // measured 0.002-0.003 deg
  }
}

}  // namespace
}  // namespace riw::visual

namespace riw::visual {
namespace {

// Keeps the points that project at least `margin` px inside the image at every given pose.
KeyframePoints keepInside(const KeyframePoints& in, const std::vector<SE3>& poses, double margin) {
  const PinholeCamera cam = scene::testCamera();
  KeyframePoints out;
  out.ref.resize(in.levels());
  out.valid.resize(in.levels());
  for (size_t i = 0; i < in.size(); ++i) {
    bool ok = true;
    for (const SE3& T : poses) ok = ok && cam.inImage(*cam.project(T * in.xyz[i].cast<double>()), margin);
    if (!ok) continue;
    out.xyz.push_back(in.xyz[i]);
    out.uv.push_back(in.uv[i]);
    for (int l = 0; l < in.levels(); ++l) {
      out.ref[l].push_back(in.ref[l][i]);
      out.valid[l].push_back(in.valid[l][i]);
    }
  }
  return out;
}

TEST(VisualAlignment, CeresSolveOfTheSameCostAgrees) {
  const Pair& p = renderedPair();
  const KeyframePoints pts = keepInside(keyframePoints(p.kf, 3), {SE3(), p.T_cur_kf}, 30.0);
  ASSERT_GT(pts.size(), 400u);
  const ImagePyramid cur(p.cur.image, 3);
  const PinholeCamera cam = scene::testCamera();

  // Our Gauss-Newton, plain least squares, no cutoff, fixed brightness: the cost Ceres sees.
  DirectAlignmentConfig cfg;
  cfg.loss = RobustLoss::kNone;
  cfg.outlier_threshold = 1000.0;
  cfg.max_threshold_doublings = 0;
  cfg.estimate_affine = false;
  cfg.max_point_stride = 1;
  cfg.max_iterations = {30};
  cfg.convergence_eps = 1e-7;
  const AlignmentResult gn = alignDirect(cur, cam, {{&pts, SE3(), {}}}, SE3(), cfg);

  // The same cost with PhotometricPatternCost (autodiff), coarse to fine from identity.
  PoseParameters pose{SE3()};
  double ab[2] = {0.0, 0.0};
  double ceres_cost = 0;
  for (int level = 2; level >= 0; --level) {
    ceres::Problem problem;
    const PinholeCamera lc = levelCamera(cam, level);
    for (size_t i = 0; i < pts.size(); ++i) {
      if (!pts.valid[level][i]) continue;
      problem.AddResidualBlock(
          PhotometricPatternCost::create(cur.level(level), lc, pts.xyz[i].cast<double>(), pts.ref[level][i]), nullptr,
          pose.q, pose.t, ab);
    }
    problem.SetManifold(pose.q, new ceres::EigenQuaternionManifold);
    problem.SetParameterBlockConstant(ab);
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::DENSE_QR;
    options.max_num_iterations = 50;
    options.function_tolerance = 1e-12;
    options.gradient_tolerance = 1e-12;
    options.parameter_tolerance = 1e-12;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
    ceres_cost = summary.final_cost;
  }
  const SE3 T_ceres = pose.toSE3();
  const auto e_gn = poseError(gn.T_cur_anchor, p.T_cur_kf), e_ceres = poseError(T_ceres, p.T_cur_kf);
  const auto e_between = poseError(gn.T_cur_anchor, T_ceres);
  std::printf("GN t_err %.5f m r_err %.5f deg | Ceres t_err %.5f m r_err %.5f deg | between %.5f m %.5f deg\n",
              e_gn.translation, e_gn.rotation_deg, e_ceres.translation, e_ceres.rotation_deg, e_between.translation,
              e_between.rotation_deg);
  EXPECT_LT(e_ceres.translation, 0.002);
  EXPECT_LT(e_between.translation, 0.001);
  EXPECT_LT(e_between.rotation_deg, 0.01);

  // Both report the same cost at the same pose (Ceres: 1/2 sum r^2).
  ResidualWeighting plain;
  plain.loss = RobustLoss::kNone;
  const NormalEquations at_ceres =
      accumulateNormalEquations(cur, cam, 0, pts, T_ceres, {}, plain, 0.1, 1);
  EXPECT_NEAR(at_ceres.stats.energy, ceres_cost, 1e-4 * ceres_cost);
  // And our optimum is no worse than Ceres' (within interpolation noise).
  const NormalEquations at_gn = accumulateNormalEquations(cur, cam, 0, pts, gn.T_cur_anchor, {}, plain, 0.1, 1);
  EXPECT_LT(at_gn.stats.energy, ceres_cost * 1.01);
}

TEST(VisualAlignment, AffineBrightnessIsEstimated) {
  const Pair& p = renderedPair();
  const KeyframePoints pts = keyframePoints(p.kf, 3);
  // I' = 1.15 I + 12. Even the unmodified pair has an affine estimate away from (0, 0): the
  // current image is sampled between pixels, and bilinear interpolation lowers its contrast
  // against the keyframe's on-pixel samples. So compare against that baseline (a0, b0):
  // I ~ exp(a0) I_kf + b0 implies I' ~ exp(a0 + log 1.15) I_kf + 1.15 b0 + 12.
  DirectAlignmentConfig cfg;
  const AlignmentResult base = alignDirect(ImagePyramid(p.cur.image, 3), scene::testCamera(), {{&pts, SE3(), {}}}, SE3(), cfg);
  cv::Mat brighter = p.cur.image * 1.15 + 12.0;
  const ImagePyramid cur(brighter, 3);
  const AlignmentResult with = alignDirect(cur, scene::testCamera(), {{&pts, SE3(), {}}}, SE3(), cfg);
  cfg.estimate_affine = false;
  const AlignmentResult without = alignDirect(cur, scene::testCamera(), {{&pts, SE3(), {}}}, SE3(), cfg);
  const auto e_with = poseError(with.T_cur_anchor, p.T_cur_kf), e_without = poseError(without.T_cur_anchor, p.T_cur_kf);
  const double a_expected = base.affine[0].a + std::log(1.15), b_expected = 1.15 * base.affine[0].b + 12.0;
  std::printf("baseline a %.4f b %.3f | brighter a %.4f (expected %.4f) b %.3f (expected %.3f) t_err %.5f | fixed: "
              "t_err %.5f inliers %zu vs %zu\n",
              base.affine[0].a, base.affine[0].b, with.affine[0].a, a_expected, with.affine[0].b, b_expected,
              e_with.translation, e_without.translation, with.stats.inliers, without.stats.inliers);
  EXPECT_NEAR(with.affine[0].a, a_expected, 0.005);
  EXPECT_NEAR(with.affine[0].b, b_expected, 1.0);
  EXPECT_LT(e_with.translation, 0.002);
  EXPECT_GT(with.stats.inliers, without.stats.inliers);
}

TEST(VisualAlignment, VisibleRatioDropsAsTheMotionGrows) {
  const Pair& p = renderedPair();
  const KeyframePoints pts = keyframePoints(p.kf, 3);
  const PinholeCamera cam = scene::testCamera();
  double last = 1.01;
  for (double s : {0.0, 0.25, 0.5, 1.0, 1.5, 2.0}) {
    // Sideways, with a growing yaw away from the scene's centre (camera frame: +x right).
    const SE3 T_world_cur = motion(1.5 * s, 0, 0, 0, 12.0 * s, 0);
    const double r = visibleRatio(pts, cam, T_world_cur.inverse());
    std::printf("motion %.2f: visible ratio %.3f\n", s, r);
    EXPECT_LE(r, last);
    last = r;
    if (s == 0.0) {
      EXPECT_DOUBLE_EQ(r, 1.0);
    }
  }
  EXPECT_LT(last, 0.5);
  // The tracker's statistic is the same quantity at the estimated pose.
  const ImagePyramid cur(p.cur.image, 3);
  const AlignmentResult a = alignDirect(cur, cam, {{&pts, SE3(), {}}}, SE3(), {});
  EXPECT_NEAR(a.stats.visible_ratio, visibleRatio(pts, cam, a.T_cur_anchor), 0.01);
  EXPECT_LT(a.stats.visible_ratio, 1.0);
}

TEST(VisualAlignment, SlidingWindowCorrectsABiasedKeyframe) {
  // Keyframes at three known poses; the newest one's depth is 6% too far (a miscalibrated or
  // mis-associated LiDAR depth): tracking against it alone is biased, the joint refinement
  // against all three is not.
  const PinholeCamera cam = scene::testCamera();
  const std::vector<SE3> kf_poses = {SE3(), motion(0.06, 0.0, 0.25, 0, -0.8, 0), motion(0.12, -0.02, 0.5, 0.3, -1.6, 0)};
  const SE3 T_world_cur = motion(0.16, -0.03, 0.72, 0.4, -2.2, 0.2);
  DirectTrackerConfig cfg;
  cfg.pyramid_levels = 3;
  DirectTracker tracker(cam, SE3(), cfg);
  for (size_t k = 0; k < kf_poses.size(); ++k) {
    const scene::Rendered r = scene::render(kf_poses[k]);
    cv::Mat depth = scene::sparsifyRows(r.depth, 3);
    if (k + 1 == kf_poses.size()) depth *= 1.06;
    tracker.setKeyframe(r.image, depth, {}, kf_poses[k]);
  }
  ASSERT_EQ(tracker.window().size(), 3u);
  const scene::Rendered cur = scene::render(T_world_cur);
  const TrackingResult t = tracker.track(cur.image, SE3());  // from the keyframe's pose
  ASSERT_TRUE(t.ok);
  const WindowRefinement w = tracker.refineWithWindow(t.T_world_cur);
  ASSERT_TRUE(w.ok);
  const auto e_track = poseError(t.T_world_cur, T_world_cur), e_window = poseError(w.T_world_cur, T_world_cur);
  std::printf("biased keyframe: tracking t_err %.4f m r_err %.4f deg | window t_err %.4f m r_err %.4f deg\n",
              e_track.translation, e_track.rotation_deg, e_window.translation, e_window.rotation_deg);
  EXPECT_GT(e_track.translation, 0.01);
  EXPECT_LT(e_window.translation, 0.5 * e_track.translation);
  EXPECT_EQ(w.keyframe_ids, (std::vector<size_t>{0, 1, 2}));
  EXPECT_EQ(w.per_keyframe.size(), 3u);
  for (const auto& s : w.per_keyframe) EXPECT_GT(s.inliers, 100u);
  // The motion model took the refined pose.
  EXPECT_LT(poseError(*tracker.motionModel().latest(), w.T_world_cur).translation, 1e-9);
}

}  // namespace
}  // namespace riw::visual
