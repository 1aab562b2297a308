#include "road_surface.hpp"

#include <algorithm>
#include <cmath>

#include "texture.hpp"

namespace riw::synth {

ElevationField::ElevationField(Rng& rng, double max_grade, double wavelength_min, double wavelength_max, int count) {
  if (max_grade <= 0 || count <= 0) return;
  for (int i = 0; i < count; ++i) {
    const double theta = rng.uniform(0, 2 * M_PI), lambda = rng.uniform(wavelength_min, wavelength_max);
    const double k = 2 * M_PI / lambda;
    // Equal shares of the grade budget: A_i |k_i| = max_grade / count.
    waves_.push_back({k * Eigen::Vector2d(std::cos(theta), std::sin(theta)), max_grade / count / k, rng.uniform(0, 2 * M_PI)});
  }
}

double ElevationField::height(const Eigen::Vector2d& p) const {
  double z = 0;
  for (const Wave& w : waves_) z += w.amplitude * std::sin(w.k.dot(p) + w.phase);
  return z;
}

Eigen::Vector2d ElevationField::gradient(const Eigen::Vector2d& p) const {
  Eigen::Vector2d g = Eigen::Vector2d::Zero();
  for (const Wave& w : waves_) g += w.amplitude * std::cos(w.k.dot(p) + w.phase) * w.k;
  return g;
}

double ElevationField::maxGrade() const {
  double g = 0;
  for (const Wave& w : waves_) g += w.amplitude * w.k.norm();
  return g;
}

namespace {
/// Zero-mean fractal noise in [-1, 1] over the xy plane: octaves of value noise with periods
/// `period`, period / 2, ... (weights halving).
double planeNoise(const Eigen::Vector2d& p, double period, int octaves, uint32_t seed) {
  double sum = 0, norm = 0, amp = 1;
  for (int o = 0; o < octaves; ++o) {
    const Eigen::Vector3f q(static_cast<float>(p.x() / period), static_cast<float>(p.y() / period), 0.0f);
    sum += amp * (2.0 * valueNoise3(q, seed + 977u * static_cast<uint32_t>(o)) - 1.0);
    norm += amp;
    amp *= 0.5;
    period *= 0.5;
  }
  return sum / norm;
}
double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}
}  // namespace

double RoadSurface::roughness(const Eigen::Vector2d& p) const {
  if (params_.roughness <= 0) return 0.0;
  // Periods 2 m and 1 m: what a 2 m plane does not absorb; the road grid (0.5 m) resolves both.
  return params_.roughness * planeNoise(p, 2.0, 2, static_cast<uint32_t>(seed_) ^ 0x5A11u);
}

double RoadSurface::terrainRelief(const Eigen::Vector2d& p) const {
  if (params_.terrain_relief <= 0) return 0.0;
  return params_.terrain_relief * planeNoise(p, 6.0, 4, static_cast<uint32_t>(seed_) ^ 0x7E77u);
}

double RoadSurface::camberWeight(const Road& road, double s) const {
  if (road.crossings.empty() || params_.camber_ramp <= 0) return 1.0;
  const double L = road.path.length();
  double d = 1e9;
  const double shifts[3] = {0.0, -L, L};  // a loop's crossings repeat every L
  const int n_shifts = road.path.closed() ? 3 : 1;
  for (const auto& c : road.crossings)
    for (int k = 0; k < n_shifts; ++k) {
      const double a = c.x() + shifts[k], b = c.y() + shifts[k];
      d = std::min(d, s < a ? a - s : (s > b ? s - b : 0.0));
    }
  return smoothstep(d / params_.camber_ramp);
}

double RoadSurface::carriageHeight(const Road& road, double s, double l) const {
  const PathPoint p = road.path.at(s);
  const double lc = std::min(std::abs(l), road.carriageHalfWidth());
  return elevation(p.offset(l)) - camberWeight(road, s) * params_.camber * lc;
}

double RoadSurface::roadHeight(const Road& road, double s, double l) const {
  // Motorways are laid and kept smoother than town streets.
  return carriageHeight(road, s, l) + (road.highway ? 0.4 : 1.0) * roughness(road.path.at(s).offset(l));
}

double RoadSurface::sidewalkHeight(const Road& road, double s, double l) const {
  const double chw = road.carriageHalfWidth();
  const Eigen::Vector2d q = road.path.at(s).offset(l);
  const double beyond = std::max(0.0, std::abs(l) - chw);
  // Paving slabs settle unevenly: relief like the road's, at a shifted position.
  return elevation(q) - camberWeight(road, s) * params_.camber * chw + road.kerb_height + params_.sidewalk_fall * beyond +
         1.2 * roughness(q + Eigen::Vector2d(517.0, 211.0));
}

SE3 RoadSurface::vehiclePose(const Road& road, double s, double l, bool forward, double a, double b) const {
  const PathPoint p = road.path.at(s);
  const double zf = 0.5 * (carriageHeight(road, s + a, l + b) + carriageHeight(road, s + a, l - b));
  const double zr = 0.5 * (carriageHeight(road, s - a, l + b) + carriageHeight(road, s - a, l - b));
  const double zl = 0.5 * (carriageHeight(road, s + a, l + b) + carriageHeight(road, s - a, l + b));
  const double zri = 0.5 * (carriageHeight(road, s + a, l - b) + carriageHeight(road, s - a, l - b));
  const double slope_s = (zf - zr) / (2 * a), slope_l = (zl - zri) / (2 * b);
  const double sign = forward ? 1.0 : -1.0;
  const Eigen::Vector2d t(std::cos(p.heading), std::sin(p.heading)), n = p.left();
  // Vehicle x along the (signed) road direction tilted by its slope, y likewise across.
  const Eigen::Vector3d x = Eigen::Vector3d(sign * t.x(), sign * t.y(), sign * slope_s).normalized();
  const Eigen::Vector3d y0 = Eigen::Vector3d(sign * n.x(), sign * n.y(), sign * slope_l).normalized();
  const Eigen::Vector3d z = x.cross(y0).normalized();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  const Eigen::Vector2d xy = p.offset(l);
  return SE3(R, Eigen::Vector3d(xy.x(), xy.y(), 0.5 * (zf + zr)));  // the wheels' mean height
}

}  // namespace riw::synth
