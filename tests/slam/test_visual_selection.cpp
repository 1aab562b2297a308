// Point selection: exclusion masks, bucketing over the grid, depth-edge (occlusion) rejection.
#include "visual_scene.hpp"

#include <riw/core/error.hpp>
#include <riw/slam/visual/keyframe_points.hpp>
#include <riw/slam/visual/point_selection.hpp>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <map>

namespace riw::visual {
namespace {

const scene::Rendered& view() {
  static const scene::Rendered r = scene::render(SE3());
  return r;
}

bool patternTouches(const cv::Mat& mask, const SelectedPoint& p) {
  for (const auto& o : kPattern)
    if (mask.at<uint8_t>(static_cast<int>(p.v) + o[1], static_cast<int>(p.u) + o[0])) return true;
  return false;
}

TEST(VisualSelection, ExclusionMaskPointsAreNeverSampled) {
  const ImagePyramid pyr(view().image, 3);
  cv::Mat mask(view().image.size(), CV_8U, cv::Scalar(0));
  cv::rectangle(mask, cv::Rect(200, 100, 180, 150), cv::Scalar(255), cv::FILLED);
  cv::circle(mask, cv::Point(520, 300), 60, cv::Scalar(255), cv::FILLED);
  PointSelectionConfig cfg;
  cfg.max_points = 0;
  const auto unmasked = selectPoints(pyr, view().depth, {}, cfg);
  const auto masked = selectPoints(pyr, view().depth, mask, cfg);
  size_t inside_before = 0;
  for (const auto& p : unmasked) inside_before += patternTouches(mask, p);
  ASSERT_GT(inside_before, 50u) << "the mask must cover textured, sampled area";
  for (const auto& p : masked) ASSERT_FALSE(patternTouches(mask, p)) << "point at " << p.u << "," << p.v;
  // Outside the mask the buckets still get their points (right next to it, too).
  size_t near_mask = 0;
  for (const auto& p : masked)
    if (p.u >= 180 && p.u < 400 && p.v >= 80 && p.v < 270) ++near_mask;
  EXPECT_GT(near_mask, 10u);
  EXPECT_GT(masked.size(), unmasked.size() / 2);
  // A mask of the wrong size is bad input.
  EXPECT_THROW(selectPoints(pyr, view().depth, cv::Mat(10, 10, CV_8U, cv::Scalar(0)), cfg), Error);
}

TEST(VisualSelection, BucketingSpreadsPointsOverEveryTexturedCell) {
  const ImagePyramid pyr(view().image, 3);
  PointSelectionConfig cfg;
  cfg.cell_size = 32;
  cfg.points_per_cell = 4;
  cfg.max_points = 0;
  const cv::Mat depth = scene::sparsifyRows(view().depth, 4);  // LiDAR-like rows
  const auto pts = selectPoints(pyr, depth, {}, cfg);
  // Which cells hold a candidate (depth, gradient above threshold, inside the border)?
  const int cells_x = (depth.cols + 31) / 32;
  std::map<int, int> candidates, chosen;
  for (int v = cfg.border; v < depth.rows - cfg.border; ++v)
    for (int u = cfg.border; u < depth.cols - cfg.border; ++u)
      if (depth.at<float>(v, u) > 0 && std::sqrt(pyr.gradientSquared(0, u, v)) >= cfg.min_gradient)
        ++candidates[(v / 32) * cells_x + u / 32];
  for (const auto& p : pts) ++chosen[(static_cast<int>(p.v) / 32) * cells_x + static_cast<int>(p.u) / 32];
  ASSERT_GT(candidates.size(), 150u);
  int cells_with_texture_but_no_point = 0;
  for (const auto& [cell, n] : candidates)
    if (!chosen.count(cell)) ++cells_with_texture_but_no_point;
  // Occlusion rejection may empty a cell whose only candidates sit on a depth edge.
  EXPECT_LE(cells_with_texture_but_no_point, static_cast<int>(candidates.size() / 50));
  for (const auto& [cell, n] : chosen) EXPECT_LE(n, cfg.points_per_cell);
  // Points of one cell keep their spacing.
  for (size_t i = 0; i < pts.size(); ++i)
    for (size_t j = i + 1; j < pts.size(); ++j) {
      const bool same_cell = static_cast<int>(pts[i].u) / 32 == static_cast<int>(pts[j].u) / 32 &&
                             static_cast<int>(pts[i].v) / 32 == static_cast<int>(pts[j].v) / 32;
      if (same_cell) {
        ASSERT_GE(std::max(std::abs(pts[i].u - pts[j].u), std::abs(pts[i].v - pts[j].v)), cfg.min_spacing);
      }
    }

  // A budget of one point per cell keeps one point in every chosen cell (rank-by-rank trim).
  PointSelectionConfig budget = cfg;
  budget.max_points = static_cast<int>(chosen.size());
  const auto trimmed = selectPoints(pyr, depth, {}, budget);
  std::map<int, int> trimmed_cells;
  for (const auto& p : trimmed) ++trimmed_cells[(static_cast<int>(p.v) / 32) * cells_x + static_cast<int>(p.u) / 32];
  EXPECT_EQ(trimmed.size(), chosen.size());
  EXPECT_EQ(trimmed_cells.size(), chosen.size());
}

TEST(VisualSelection, PrefersHighGradientAndDropsPointsSeenThroughDepthEdges) {
  // Left half: a dark/bright vertical stripe pattern; depth 5 m on columns < 60, 20 m beyond.
  cv::Mat img(80, 120, CV_32F);
  for (int v = 0; v < img.rows; ++v)
    for (int u = 0; u < img.cols; ++u) img.at<float>(v, u) = 128.0f + 80.0f * std::sin(u * 0.7f) * std::cos(v * 0.3f);
  cv::Mat depth(img.size(), CV_32F, cv::Scalar(0));
  for (int v = 0; v < img.rows; v += 2)
    for (int u = 0; u < img.cols; ++u) depth.at<float>(v, u) = u < 60 ? 5.0f : 20.0f;
  const ImagePyramid pyr(img, 1);
  PointSelectionConfig cfg;
  cfg.cell_size = 200;  // one cell: the best gradients win
  cfg.points_per_cell = 100000;
  cfg.min_spacing = 0;
  cfg.max_points = 0;
  cfg.occlusion_radius = 2;
  const auto pts = selectPoints(pyr, depth, {}, cfg);
  ASSERT_FALSE(pts.empty());
  for (size_t i = 1; i < pts.size(); ++i) EXPECT_GE(pts[i - 1].gradient, pts[i].gradient);  // one bucket: by gradient
  for (const auto& p : pts) {
    EXPECT_GE(p.gradient, cfg.min_gradient);
    // Background points within 2 px of the foreground (columns 60, 61) are ambiguous: dropped.
    EXPECT_FALSE(p.u >= 60 && p.u <= 61) << p.u;
    EXPECT_FLOAT_EQ(p.depth, p.u < 60 ? 5.0f : 20.0f);
  }
  cfg.occlusion_radius = 0;
  bool edge_kept = false;
  for (const auto& p : selectPoints(pyr, depth, {}, cfg)) edge_kept |= p.u >= 60 && p.u <= 61;
  EXPECT_TRUE(edge_kept);
}

TEST(VisualSelection, KeyframePointsBackProjectAndSampleEveryLevel) {
  const ImagePyramid pyr(view().image, 3);
  const auto sel = selectPoints(pyr, view().depth, {}, {});
  const KeyframePoints kp = makeKeyframePoints(pyr, scene::testCamera(), sel);
  ASSERT_EQ(kp.size(), sel.size());
  ASSERT_EQ(kp.levels(), 3);
  const PinholeCamera cam = scene::testCamera();
  for (size_t i = 0; i < kp.size(); i += 37) {
    const Eigen::Vector2d uv = *cam.project(kp.xyz[i].cast<double>());
    EXPECT_NEAR(uv.x(), sel[i].u, 1e-3);
    EXPECT_NEAR(uv.y(), sel[i].v, 1e-3);
    EXPECT_NEAR(kp.xyz[i].z(), sel[i].depth, 1e-5);
    EXPECT_TRUE(kp.valid[0][i]);
    EXPECT_FLOAT_EQ(kp.ref[0][i][4], pyr.intensity(0, static_cast<int>(sel[i].u), static_cast<int>(sel[i].v)));
  }
}

}  // namespace
}  // namespace riw::visual
