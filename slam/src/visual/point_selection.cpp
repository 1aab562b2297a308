#include <riw/core/error.hpp>
#include <riw/slam/visual/photometric_residual.hpp>
#include <riw/slam/visual/point_selection.hpp>

#include <algorithm>
#include <cmath>

namespace riw::visual {

void PointSelectionConfig::read(ConfigReader& section) {
  section.get("cell_size", cell_size, 4, 512)
      .get("points_per_cell", points_per_cell, 1, 1000)
      .get("min_gradient", min_gradient, 0.0, 255.0)
      .get("min_spacing", min_spacing, 0, 64)
      .get("border", border, kPatternPadding + 1, 256)
      .get("occlusion_radius", occlusion_radius, 0, 16)
      .get("occlusion_ratio", occlusion_ratio, 0.0, 1.0)
      .get("max_points", max_points, 0, 1000000);
}

namespace {

bool patternMasked(const cv::Mat& mask, int u, int v) {
  for (const auto& o : kPattern)
    if (mask.at<uint8_t>(v + o[1], u + o[0]) != 0) return true;
  return false;
}

// A nearer LiDAR return within the radius means this pixel sits at a depth edge where the
// LiDAR (mounted above the camera) sees background the camera may not: depth is ambiguous.
bool occluded(const cv::Mat& depth, int u, int v, float d, int radius, float ratio) {
  const float limit = d * (1.0f - ratio);
  const int u0 = std::max(0, u - radius), u1 = std::min(depth.cols - 1, u + radius);
  const int v0 = std::max(0, v - radius), v1 = std::min(depth.rows - 1, v + radius);
  for (int y = v0; y <= v1; ++y) {
    const float* row = depth.ptr<float>(y);
    for (int x = u0; x <= u1; ++x)
      if (row[x] > 0.0f && row[x] < limit) return true;
  }
  return false;
}

struct Candidate {
  SelectedPoint point;
  int rank = 0;  // order of selection inside its bucket
};

}  // namespace

std::vector<SelectedPoint> selectPoints(const ImagePyramid& pyramid, const cv::Mat& depth, const cv::Mat& exclusion_mask,
                                        const PointSelectionConfig& config) {
  if (pyramid.empty()) throw Error("visual: point selection on an empty pyramid");
  const int w = pyramid.width(0), h = pyramid.height(0);
  if (depth.type() != CV_32F || depth.cols != w || depth.rows != h)
    throw Error("visual: depth map must be CV_32F of the image size " + std::to_string(w) + "x" + std::to_string(h));
  const bool has_mask = !exclusion_mask.empty();
  if (has_mask && (exclusion_mask.type() != CV_8U || exclusion_mask.cols != w || exclusion_mask.rows != h))
    throw Error("visual: exclusion mask must be CV_8U of the image size");
  if (config.cell_size <= 0 || config.points_per_cell <= 0) throw Error("visual: bad point-selection grid");

  const int border = std::max(config.border, kPatternPadding + 1);
  const int cells_x = (w + config.cell_size - 1) / config.cell_size;
  const int cells_y = (h + config.cell_size - 1) / config.cell_size;
  std::vector<std::vector<SelectedPoint>> buckets(static_cast<size_t>(cells_x) * cells_y);
  const float min_g2 = static_cast<float>(config.min_gradient * config.min_gradient);
  const float ratio = static_cast<float>(config.occlusion_ratio);

  for (int v = border; v < h - border; ++v) {
    const float* drow = depth.ptr<float>(v);
    for (int u = border; u < w - border; ++u) {
      const float d = drow[u];
      if (!(d > 0.0f) || !std::isfinite(d)) continue;
      const float g2 = pyramid.gradientSquared(0, u, v);
      if (g2 < min_g2) continue;
      if (has_mask && patternMasked(exclusion_mask, u, v)) continue;
      if (config.occlusion_radius > 0 && occluded(depth, u, v, d, config.occlusion_radius, ratio)) continue;
      buckets[static_cast<size_t>(v / config.cell_size) * cells_x + u / config.cell_size].push_back(
          {static_cast<float>(u), static_cast<float>(v), d, std::sqrt(g2)});
    }
  }

  std::vector<Candidate> chosen;
  for (auto& bucket : buckets) {
    std::sort(bucket.begin(), bucket.end(),
              [](const SelectedPoint& a, const SelectedPoint& b) { return a.gradient > b.gradient; });
    int taken = 0;
    const size_t first = chosen.size();
    for (const SelectedPoint& p : bucket) {
      if (taken >= config.points_per_cell) break;
      bool too_close = false;
      for (size_t j = first; j < chosen.size() && !too_close; ++j)
        too_close = std::max(std::abs(chosen[j].point.u - p.u), std::abs(chosen[j].point.v - p.v)) <
                    static_cast<float>(config.min_spacing);
      if (too_close) continue;
      chosen.push_back({p, taken++});
    }
  }
  // Over budget: keep every bucket's best point first, then every bucket's second, ...
  if (config.max_points > 0 && chosen.size() > static_cast<size_t>(config.max_points)) {
    std::stable_sort(chosen.begin(), chosen.end(), [](const Candidate& a, const Candidate& b) {
      return a.rank != b.rank ? a.rank < b.rank : a.point.gradient > b.point.gradient;
    });
    chosen.resize(config.max_points);
  }
  std::vector<SelectedPoint> out;
  out.reserve(chosen.size());
  for (const Candidate& c : chosen) out.push_back(c.point);
  return out;
}

}  // namespace riw::visual
