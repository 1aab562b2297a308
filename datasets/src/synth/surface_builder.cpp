#include "surface_builder.hpp"

#include <cmath>

namespace riw::synth {

std::vector<double> evenSamples(double a, double b, double step) {
  const int n = std::max(1, static_cast<int>(std::ceil((b - a) / step - 1e-9)));
  std::vector<double> out(static_cast<size_t>(n) + 1);
  for (int i = 0; i <= n; ++i) out[static_cast<size_t>(i)] = a + (b - a) * i / n;
  return out;
}

namespace {
Eigen::Vector3f at(const RoadPath& path, double s, double l, double z) {
  const Eigen::Vector2d q = path.at(s).offset(l);
  return {static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(z)};
}
}  // namespace

void roadGrid(MeshBuilder& b, const RoadPath& path, double s0, double s1, double ds, const std::vector<double>& ls,
              const SurfaceHeight& height, uint16_t material) {
  if (s1 <= s0 || ls.size() < 2) return;
  const std::vector<double> ss = evenSamples(s0, s1, ds);
  const size_t nl = ls.size();
  std::vector<uint32_t> prev(nl), cur(nl);
  for (size_t i = 0; i < ss.size(); ++i) {
    const PathPoint p = path.at(ss[i]);
    for (size_t j = 0; j < nl; ++j) {
      const Eigen::Vector2d q = p.offset(ls[j]);
      cur[j] = b.vertex({static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(height(ss[i], ls[j]))});
    }
    if (i > 0)
      for (size_t j = 0; j + 1 < nl; ++j) {
        // Alternate the diagonals so that the relief has no preferred direction.
        if ((i + j) & 1) {
          b.triangle(prev[j], cur[j], cur[j + 1], material);
          b.triangle(prev[j], cur[j + 1], prev[j + 1], material);
        } else {
          b.triangle(prev[j], cur[j], prev[j + 1], material);
          b.triangle(cur[j], cur[j + 1], prev[j + 1], material);
        }
      }
    prev.swap(cur);
  }
}

void roadWall(MeshBuilder& b, const RoadPath& path, double s0, double s1, double ds, double l, const SurfaceHeight& z_lo,
              const SurfaceHeight& z_hi, uint16_t material) {
  if (s1 <= s0) return;
  const std::vector<double> ss = evenSamples(s0, s1, ds);
  uint32_t lo_prev = 0, hi_prev = 0;
  for (size_t i = 0; i < ss.size(); ++i) {
    const uint32_t lo = b.vertex(at(path, ss[i], l, z_lo(ss[i], l))), hi = b.vertex(at(path, ss[i], l, z_hi(ss[i], l)));
    if (i > 0) {
      b.triangle(lo_prev, lo, hi, material);
      b.triangle(lo_prev, hi, hi_prev, material);
    }
    lo_prev = lo;
    hi_prev = hi;
  }
}

void roadEndCap(MeshBuilder& b, const RoadPath& path, double s, double l0, double l1, const SurfaceHeight& z_lo,
                const SurfaceHeight& z_hi, uint16_t material) {
  const std::vector<double> ls = evenSamples(l0, l1, 0.5);
  for (size_t j = 0; j + 1 < ls.size(); ++j)
    b.quad(at(path, s, ls[j], z_lo(s, ls[j])), at(path, s, ls[j + 1], z_lo(s, ls[j + 1])),
           at(path, s, ls[j + 1], z_hi(s, ls[j + 1])), at(path, s, ls[j], z_hi(s, ls[j])), material);
}

void roadSlab(MeshBuilder& b, const RoadPath& path, double s0, double s1, double ds, double l0, double l1,
              const SurfaceHeight& z_bottom, const SurfaceHeight& z_top, uint16_t material, double jitter, Rng* rng) {
  if (s1 <= s0 || l1 <= l0) return;
  const std::vector<double> ss = evenSamples(s0, s1, ds);
  const std::vector<double> ls = evenSamples(l0, l1, ds);
  // Vertex rows: one cross-section per s: bottom-left, top across ls, bottom-right.
  const size_t row = ls.size() + 2;
  std::vector<uint32_t> prev(row), cur(row);
  auto jit = [&]() { return (jitter > 0 && rng) ? rng->uniform(-jitter, jitter) : 0.0; };
  for (size_t i = 0; i < ss.size(); ++i) {
    const double s = ss[i];
    const bool end = i == 0 || i + 1 == ss.size();
    const double je = end ? 0.0 : 1.0;  // the end caps stay flat so that they close the slab
    cur[0] = b.vertex(at(path, s, l0, z_bottom(s, l0)));
    for (size_t j = 0; j < ls.size(); ++j) {
      const bool side = j == 0 || j + 1 == ls.size();
      const double dl = side ? je * jit() : 0.0;
      cur[j + 1] = b.vertex(at(path, s, ls[j] + dl, z_top(s, ls[j]) + je * jit()));
    }
    cur[row - 1] = b.vertex(at(path, s, l1, z_bottom(s, l1)));
    if (i > 0)
      for (size_t j = 0; j + 1 < row; ++j) {
        b.triangle(prev[j], cur[j], cur[j + 1], material);
        b.triangle(prev[j], cur[j + 1], prev[j + 1], material);
      }
    if (end)  // end cap: fan over the cross-section, closed by the bottom edge
      for (size_t j = 1; j + 1 < row; ++j) b.triangle(cur[0], cur[j], cur[j + 1], material);
    prev.swap(cur);
  }
  // Bottom face (hidden under the ground, but it keeps the slab closed for the camera's normals).
  roadGrid(b, path, s0, s1, ds, {l0, l1}, z_bottom, material);
}

void standingBox(MeshBuilder& b, const Eigen::Vector3f& base, const Eigen::Vector3f& half, float yaw, uint16_t material) {
  b.box(base + Eigen::Vector3f(0, 0, half.z()), half, yaw, material);
}

}  // namespace riw::synth
