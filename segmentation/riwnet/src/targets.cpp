#include <riw/core/error.hpp>
#include <riw/riwnet/targets.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace riw::riwnet {

namespace {
/// Geometry of one non-empty instance mask, in input pixels.
struct InstanceGeometry {
  double scale = 0, centre_y = 0, centre_x = 0, box_h = 0, box_w = 0;
};

InstanceGeometry measure(const torch::Tensor& mask /* [H, W] bool */) {
  const torch::Tensor rows = mask.any(1).nonzero().flatten(), cols = mask.any(0).nonzero().flatten();
  const torch::Tensor points = mask.nonzero().to(torch::kFloat64);  // [n, 2] (y, x)
  InstanceGeometry g;
  g.box_h = static_cast<double>(rows.max().item<int64_t>() - rows.min().item<int64_t>() + 1);
  g.box_w = static_cast<double>(cols.max().item<int64_t>() - cols.min().item<int64_t>() + 1);
  g.scale = std::sqrt(g.box_w * g.box_h);
  const torch::Tensor centre = points.mean(0);
  g.centre_y = centre[0].item<double>();
  g.centre_x = centre[1].item<double>();
  return g;
}

/// Grid index of position p in [0, extent) on a grid of `grid` cells (reference: (p / extent) // (1 / S)).
int64_t cellOf(double p, double extent, int64_t grid) {
  return static_cast<int64_t>(std::floor(p / extent * static_cast<double>(grid)));
}

/// Inclusive cell range along one axis: the centre region, at most one cell around the centre cell.
std::pair<int64_t, int64_t> cellRange(double centre, double half, double extent, int64_t grid) {
  const int64_t c = cellOf(centre, extent, grid);
  const int64_t lo = std::max<int64_t>(0, cellOf(centre - half, extent, grid));
  const int64_t hi = std::min<int64_t>(grid - 1, cellOf(centre + half, extent, grid));
  return {std::max(lo, c - 1), std::min(hi, c + 1)};
}
}  // namespace

torch::Tensor downscaleTargetMasks(const torch::Tensor& masks, int64_t feature_height, int64_t feature_width) {
  if (masks.dim() != 3) throw Error("target masks must be [N, H, W]");
  if (masks.size(0) == 0) return torch::zeros({0, feature_height, feature_width});
  namespace F = torch::nn::functional;
  const torch::Tensor soft = F::interpolate(masks.to(torch::kFloat32).unsqueeze(1),
                                            F::InterpolateFuncOptions().size(std::vector<int64_t>{feature_height, feature_width})
                                                .mode(torch::kBilinear).align_corners(false));
  return (soft.squeeze(1) >= 0.5).to(torch::kFloat32);
}

std::vector<LevelTargets> assignTargets(const GroundTruth& gt, const HeadConfig& config, int64_t feature_height, int64_t feature_width) {
  validateHeadConfig(config);
  if (gt.masks.dim() != 3 || gt.labels.dim() != 1 || gt.masks.size(0) != gt.labels.size(0))
    throw Error("ground truth: masks must be [N, H, W] and labels [N]");
  const int64_t height = gt.masks.size(1), width = gt.masks.size(2);
  if (height != 4 * feature_height || width != 4 * feature_width)
    throw Error("ground truth: masks are " + std::to_string(height) + "x" + std::to_string(width) +
                ", expected 4x the mask feature size " + std::to_string(feature_height) + "x" + std::to_string(feature_width));
  const torch::Tensor masks = gt.masks.to(torch::kCPU) != 0;
  const torch::Tensor labels = gt.labels.to(torch::kCPU).to(torch::kInt64);
  const int64_t count = masks.size(0);
  if (count > 0 && (labels.min().item<int64_t>() < 0 || labels.max().item<int64_t>() >= config.num_classes))
    throw Error("ground truth: labels must lie in 0.." + std::to_string(config.num_classes - 1));

  std::vector<bool> present(count);
  std::vector<InstanceGeometry> geometry(count);
  for (int64_t n = 0; n < count; ++n) {
    present[n] = masks[n].any().item<bool>();
    if (present[n]) geometry[n] = measure(masks[n]);
  }
  torch::Tensor small;  // lazily: all target masks at 1/4, used when some level has positives

  std::vector<LevelTargets> out;
  for (size_t level = 0; level < config.grids.size(); ++level) {
    const int64_t grid = config.grids[level];
    const auto [lo_scale, hi_scale] = config.scale_ranges[level];
    std::vector<int64_t> owner(static_cast<size_t>(grid * grid), -1);  // instance per cell; later ones overwrite
    for (int64_t n = 0; n < count; ++n) {
      const InstanceGeometry& g = geometry[n];
      if (!present[n] || g.scale < lo_scale || g.scale > hi_scale) continue;
      const auto [top, down] = cellRange(g.centre_y, 0.5 * config.sigma * g.box_h, static_cast<double>(height), grid);
      const auto [left, right] = cellRange(g.centre_x, 0.5 * config.sigma * g.box_w, static_cast<double>(width), grid);
      for (int64_t i = top; i <= down; ++i)
        for (int64_t j = left; j <= right; ++j) owner[static_cast<size_t>(i * grid + j)] = n;
    }
    LevelTargets t;
    t.category = torch::full({grid * grid}, config.num_classes, torch::kInt64);
    std::vector<int64_t> cells, owners;
    for (int64_t k = 0; k < grid * grid; ++k)
      if (owner[static_cast<size_t>(k)] >= 0) {
        cells.push_back(k);
        owners.push_back(owner[static_cast<size_t>(k)]);
      }
    t.positive_index = torch::tensor(cells, torch::kInt64).reshape({-1});
    const torch::Tensor owner_index = torch::tensor(owners, torch::kInt64).reshape({-1});
    t.positive = torch::zeros({grid * grid}, torch::kBool);
    if (!cells.empty()) {
      if (!small.defined()) small = downscaleTargetMasks(masks, feature_height, feature_width);
      t.positive.index_fill_(0, t.positive_index, true);
      t.category.index_put_({t.positive_index}, labels.index_select(0, owner_index));
      t.masks = small.index_select(0, owner_index);
    } else {
      t.masks = torch::zeros({0, feature_height, feature_width});
    }
    t.category = t.category.view({grid, grid});
    out.push_back(std::move(t));
  }
  return out;
}

}  // namespace riw::riwnet
