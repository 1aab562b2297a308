// The ground beside the roads: the elevation field and cross-section (buildSurface) and the
// grass terrain (buildTerrain): a height field of the field plus relief, pressed below the
// road and sidewalk surfaces along every road and rising back to its natural level in a bank
// beside them. Tiles of 16 m get 1 m cells near the roads (where the LiDAR samples densely),
// coarser cells farther away; skirts close the cracks between tiles of different resolution.
#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "surface_builder.hpp"
#include "world.hpp"

namespace riw::synth {

void buildSurface(WorldContext& w) {
  const ScenarioConfig& c = w.config;
  Rng rng(hash3(c.seed, 0x5E1EFull, 0));  // own stream: the rest of the layout keeps its draws
  ElevationField field(rng, c.max_grade, 0.6 * c.grade_wavelength, 1.4 * c.grade_wavelength, 3);
  SurfaceParams p;
  p.camber = c.camber;
  p.roughness = c.road_roughness;
  p.terrain_relief = c.terrain_relief;
  w.surface = RoadSurface(std::move(field), p, c.seed);
  for (Road& r : w.roads) r.kerb_height = r.sidewalk_width > 0 ? std::max(0.0, c.kerb_height + rng.uniform(-0.02, 0.02)) : 0.0;
}

namespace {

constexpr double kTile = 16.0;

int64_t latticeKey(int64_t x, int64_t y) { return (x + (1ll << 30)) * (1ll << 31) + (y + (1ll << 30)); }

/// Highest terrain height a 1 m lattice vertex may have next to road r at road coordinates
/// (s, l): under the carriageway and sidewalks it is 15 cm below them; beyond, a bank rises at
/// 1:4 from just below the outer edge (kerb-less edges: the carriageway's).
double terrainCap(const RoadSurface& surf, const Road& r, double s, double l) {
  const double a = std::abs(l), sgn = l < 0 ? -1.0 : 1.0, chw = r.carriageHalfWidth();
  const bool walk = r.sidewalk_width > 0 && !r.inCrossing(s, 1.0);
  if (a <= chw) return surf.carriageHeight(r, s, l) - 0.15;
  if (walk && a <= chw + r.sidewalk_width) return surf.sidewalkHeight(r, s, l) - 0.15;
  const double edge_l = walk ? chw + r.sidewalk_width : chw;
  const double edge = walk ? surf.sidewalkHeight(r, s, sgn * edge_l) - 0.03 : surf.carriageHeight(r, s, sgn * edge_l) - 0.05;
  return edge + 0.25 * (a - edge_l);
}

/// Caps of the lattice vertices near the roads: sampled every 0.5 m along and across each road,
/// each sample evaluated at its nearest vertex's own road coordinates.
std::unordered_map<int64_t, float> roadCaps(const WorldContext& w) {
  std::unordered_map<int64_t, float> caps;
  for (const Road& r : w.roads) {
    const double band = r.totalHalfWidth() + 3.0;
    for (double s : evenSamples(0.0, r.path.length(), 0.5)) {
      const PathPoint p = r.path.at(s);
      const Eigen::Vector2d t(std::cos(p.heading), std::sin(p.heading)), n = p.left();
      for (double l = -band; l <= band + 1e-9; l += 0.5) {
        const Eigen::Vector2d q = p.offset(l);
        const int64_t vx = std::llround(q.x()), vy = std::llround(q.y());
        const Eigen::Vector2d d = Eigen::Vector2d(static_cast<double>(vx), static_cast<double>(vy)) - q;
        const float cap = static_cast<float>(terrainCap(w.surface, r, s + d.dot(t), l + d.dot(n)));
        auto it = caps.emplace(latticeKey(vx, vy), cap).first;
        it->second = std::min(it->second, cap);
      }
    }
  }
  return caps;
}

}  // namespace

void buildTerrain(WorldContext& w) {
  Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
  std::vector<Eigen::Vector2d> centre;  // road centre-line samples for the tiles' resolution
  double band = 0;
  for (const Road& r : w.roads) {
    band = std::max(band, r.totalHalfWidth());
    for (double s : evenSamples(0.0, r.path.length(), 8.0)) {
      const Eigen::Vector2d p = r.path.at(s).p;
      centre.push_back(p);
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  lo.array() -= 400.0;
  hi.array() += 400.0;
  const int64_t tx0 = static_cast<int64_t>(std::floor(lo.x() / kTile)), tx1 = static_cast<int64_t>(std::ceil(hi.x() / kTile));
  const int64_t ty0 = static_cast<int64_t>(std::floor(lo.y() / kTile)), ty1 = static_cast<int64_t>(std::ceil(hi.y() / kTile));
  const int64_t nx = tx1 - tx0, ny = ty1 - ty0;
  // Cell size per tile from the distance of its centre to the nearest road sample.
  std::vector<double> cell(static_cast<size_t>(nx * ny));
  for (int64_t j = 0; j < ny; ++j)
    for (int64_t i = 0; i < nx; ++i) {
      const Eigen::Vector2d c((static_cast<double>(tx0 + i) + 0.5) * kTile, (static_cast<double>(ty0 + j) + 0.5) * kTile);
      double d2 = 1e18;
      for (const auto& p : centre) d2 = std::min(d2, (p - c).squaredNorm());
      const double d = std::sqrt(d2) - band;
      cell[static_cast<size_t>(j * nx + i)] = d < 24.0 ? 1.0 : d < 64.0 ? 2.0 : d < 160.0 ? 4.0 : kTile;
    }
  const std::unordered_map<int64_t, float> caps = roadCaps(w);
  auto height = [&](double x, double y) {
    double z = w.surface.naturalTerrain({x, y});
    const double rx = std::round(x), ry = std::round(y);
    if (std::abs(rx - x) < 1e-6 && std::abs(ry - y) < 1e-6) {
      const auto it = caps.find(latticeKey(static_cast<int64_t>(rx), static_cast<int64_t>(ry)));
      if (it != caps.end()) z = std::min(z, static_cast<double>(it->second));
    }
    return static_cast<float>(z);
  };
  Mesh ground;
  ground.name = "terrain";
  MeshBuilder b(ground);
  const uint16_t mat = w.mat.terrain;
  for (int64_t j = 0; j < ny; ++j)
    for (int64_t i = 0; i < nx; ++i) {
      const double h = cell[static_cast<size_t>(j * nx + i)];
      const int n = static_cast<int>(std::lround(kTile / h));
      const double x0 = static_cast<double>(tx0 + i) * kTile, y0 = static_cast<double>(ty0 + j) * kTile;
      std::vector<uint32_t> id(static_cast<size_t>((n + 1) * (n + 1)));
      for (int v = 0; v <= n; ++v)
        for (int u = 0; u <= n; ++u) {
          const double x = x0 + u * h, y = y0 + v * h;
          id[static_cast<size_t>(v * (n + 1) + u)] = b.vertex({static_cast<float>(x), static_cast<float>(y), height(x, y)});
        }
      for (int v = 0; v < n; ++v)
        for (int u = 0; u < n; ++u) {
          const uint32_t a = id[static_cast<size_t>(v * (n + 1) + u)], bb = id[static_cast<size_t>(v * (n + 1) + u + 1)];
          const uint32_t c = id[static_cast<size_t>((v + 1) * (n + 1) + u + 1)], d = id[static_cast<size_t>((v + 1) * (n + 1) + u)];
          if ((u + v) & 1) {
            b.triangle(a, bb, c, mat);
            b.triangle(a, c, d, mat);
          } else {
            b.triangle(a, bb, d, mat);
            b.triangle(bb, c, d, mat);
          }
        }
      // Skirts (1 m down) on the edges whose neighbour has another resolution or is missing.
      const int64_t di[4] = {0, 1, 0, -1}, dj[4] = {-1, 0, 1, 0};
      for (int e = 0; e < 4; ++e) {
        const int64_t ni = i + di[e], nj = j + dj[e];
        const bool same = ni >= 0 && nj >= 0 && ni < nx && nj < ny && cell[static_cast<size_t>(nj * nx + ni)] == h;
        if (same) continue;
        for (int k = 0; k < n; ++k) {
          int u0, v0, u1, v1;
          if (e == 0) u0 = k, v0 = 0, u1 = k + 1, v1 = 0;
          else if (e == 1) u0 = n, v0 = k, u1 = n, v1 = k + 1;
          else if (e == 2) u0 = k, v0 = n, u1 = k + 1, v1 = n;
          else u0 = 0, v0 = k, u1 = 0, v1 = k + 1;
          const Eigen::Vector3f p0 = ground.vertices[id[static_cast<size_t>(v0 * (n + 1) + u0)]];
          const Eigen::Vector3f p1 = ground.vertices[id[static_cast<size_t>(v1 * (n + 1) + u1)]];
          b.quad(p0, p1, p1 - Eigen::Vector3f(0, 0, 1.0f), p0 - Eigen::Vector3f(0, 0, 1.0f), mat);
        }
      }
    }
  w.addStatic(w.addMesh(std::move(ground)), cls::kTerrain);
}

}  // namespace riw::synth
