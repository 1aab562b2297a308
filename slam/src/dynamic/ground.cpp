#include <riw/core/config.hpp>
#include <riw/slam/dynamic/ground.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace riw::slam {

void GroundConfig::read(ConfigReader& section) {
  section.get("cell_size", cell_size, 0.05, 10.0)
      .get("window_cells", window_cells, 0, 20)
      .get("height_threshold", height_threshold, 0.0, 5.0)
      .get("max_ground_z", max_ground_z, -100.0, 100.0)
      .get("max_range", max_range, 1.0, 1000.0);
}

namespace {
// Separable minimum filter of radius r over an n x n grid (rows, then columns).
std::vector<float> minFilter(const std::vector<float>& grid, int n, int r) {
  if (r == 0) return grid;
  std::vector<float> rows(grid.size()), out(grid.size());
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      float m = std::numeric_limits<float>::infinity();
      for (int k = std::max(0, x - r); k <= std::min(n - 1, x + r); ++k) m = std::min(m, grid[y * n + k]);
      rows[y * n + x] = m;
    }
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      float m = std::numeric_limits<float>::infinity();
      for (int k = std::max(0, y - r); k <= std::min(n - 1, y + r); ++k) m = std::min(m, rows[k * n + x]);
      out[y * n + x] = m;
    }
  return out;
}
}  // namespace

std::vector<uint8_t> classifyGround(const PointCloud& scan, const GroundConfig& config) {
  std::vector<uint8_t> ground(scan.size(), 0);
  const double range = config.max_range;
  const int half = static_cast<int>(std::ceil(range / config.cell_size));
  const int n = 2 * half;
  const float inv = static_cast<float>(1.0 / config.cell_size);
  std::vector<int32_t> cell(scan.size(), -1);
  std::vector<float> min_z(static_cast<size_t>(n) * n, std::numeric_limits<float>::infinity());
  for (size_t i = 0; i < scan.size(); ++i) {
    const Eigen::Vector3f& p = scan.xyz[i];
    if (!p.allFinite()) continue;
    const int cx = static_cast<int>(std::floor(p.x() * inv)) + half;
    const int cy = static_cast<int>(std::floor(p.y() * inv)) + half;
    if (cx < 0 || cy < 0 || cx >= n || cy >= n) continue;
    cell[i] = cy * n + cx;
    min_z[cell[i]] = std::min(min_z[cell[i]], p.z());
  }
  const std::vector<float> local = minFilter(min_z, n, config.window_cells);
  const float thr = static_cast<float>(config.height_threshold);
  const float max_z = static_cast<float>(config.max_ground_z);
  for (size_t i = 0; i < scan.size(); ++i) {
    if (cell[i] < 0) continue;
    const float g = local[cell[i]];
    ground[i] = (g <= max_z && scan.xyz[i].z() <= g + thr) ? 1 : 0;
  }
  return ground;
}

}  // namespace riw::slam
