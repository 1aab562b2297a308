#include <riw/core/error.hpp>
#include <riw/slam/map/map_ground_height.hpp>

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <limits>

namespace riw::slam {

namespace {
/// Least-squares plane z = a x + b y + c through the points whose |z - plane| (or, for the first
/// fit, z - floor) is within band; false when too few points or ill-conditioned.
bool fitPlane(const std::vector<Eigen::Vector3f>& pts, const Eigen::Vector3f& centre, float floor_z, float band,
              const Eigen::Vector3f* previous, int min_points, Eigen::Vector3f& abc) {
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  int used = 0;
  for (const Eigen::Vector3f& p : pts) {
    // Centred coordinates keep the normal equations well conditioned far from the origin.
    const double x = p.x() - centre.x(), y = p.y() - centre.y();
    const float ref = previous ? (*previous)(0) * static_cast<float>(x) + (*previous)(1) * static_cast<float>(y) + (*previous)(2)
                               : floor_z;
    const float d = p.z() - ref;
    if (previous ? std::abs(d) > band : d > band) continue;
    const Eigen::Vector3d row(x, y, 1.0);
    ata += row * row.transpose();
    atb += row * static_cast<double>(p.z());
    ++used;
  }
  if (used < min_points) return false;
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(ata);
  if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-6)) return false;
  abc = ldlt.solve(atb).cast<float>();
  return abc.allFinite();
}
}  // namespace

uint64_t MapGroundHeight::cellKey(const Eigen::Vector3f& p) const {
  return packVoxelKey({static_cast<int32_t>(std::floor(p.x() * inv_cell_)),
                       static_cast<int32_t>(std::floor(p.y() * inv_cell_)), 0});
}

MapGroundHeight::MapGroundHeight(const std::vector<Eigen::Vector3f>& points, double cell, int window_cells,
                                 const GroundPlaneParams& params)
    : inv_cell_(static_cast<float>(1.0 / cell)), index_(points.size() / 4 + 16) {
  if (!(cell > 0) || window_cells < 0) throw Error("MapGroundHeight: cell must be positive, window_cells >= 0");
  std::vector<VoxelKey> keys;
  std::vector<Eigen::Vector3f> lowest;  // the lowest point of each cell
  for (const Eigen::Vector3f& p : points) {
    if (!p.allFinite()) continue;
    const uint32_t slot = index_.insert(cellKey(p), static_cast<uint32_t>(keys.size()));
    if (slot == keys.size()) {
      keys.push_back({static_cast<int32_t>(std::floor(p.x() * inv_cell_)),
                      static_cast<int32_t>(std::floor(p.y() * inv_cell_)), 0});
      lowest.push_back(p);
    }
    if (p.z() < lowest[slot].z()) lowest[slot] = p;
  }
  plane_.resize(keys.size());
  std::vector<Eigen::Vector3f> window;
  for (size_t s = 0; s < keys.size(); ++s) {
    window.clear();
    float floor_z = std::numeric_limits<float>::infinity();
    for (int dx = -window_cells; dx <= window_cells; ++dx)
      for (int dy = -window_cells; dy <= window_cells; ++dy) {
        const uint32_t o = index_.find(packVoxelKey({keys[s].x + dx, keys[s].y + dy, 0}));
        if (o == VoxelHashMap::kNone) continue;
        window.push_back(lowest[o]);
        floor_z = std::min(floor_z, lowest[o].z());
      }
    Eigen::Vector3f abc(0.f, 0.f, floor_z);  // the window's minimum
    const Eigen::Vector3f centre = lowest[s];
    Eigen::Vector3f fit;
    bool ok = params.fit_plane && fitPlane(window, centre, floor_z, params.seed_band, nullptr, params.min_cells, fit);
    for (int refit = 0; ok && refit < 2; ++refit) {  // the second refit settles what the first moved
      const Eigen::Vector3f previous = fit;
      ok = fitPlane(window, centre, floor_z, params.inlier_band, &previous, params.min_cells, fit);
    }
    if (ok && std::abs(fit(0)) <= params.max_slope && std::abs(fit(1)) <= params.max_slope) abc = fit;
    // Stored in world coordinates: c absorbs the centring.
    plane_[s] = {abc(0), abc(1), abc(2) - abc(0) * centre.x() - abc(1) * centre.y()};
  }
}

float MapGroundHeight::heightAbove(const Eigen::Vector3f& p) const {
  const uint32_t s = p.allFinite() ? index_.find(cellKey(p)) : VoxelHashMap::kNone;
  if (s == VoxelHashMap::kNone) return std::numeric_limits<float>::infinity();
  const Eigen::Vector3f& abc = plane_[s];
  return p.z() - (abc(0) * p.x() + abc(1) * p.y() + abc(2));
}

}  // namespace riw::slam
