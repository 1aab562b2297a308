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
    EXPECT_LT(e.translation, 0.005);
    EXPECT_LT(e.rotation_deg, 0.03);
  }
}

}  // namespace
}  // namespace riw::visual
