#pragma once
// Axis-aligned boxes and ray casting against them, for the map-cleaning tests' constructed
// scenes (moved, appearing and platoon boxes seen by an HDL-64E-like scan).
#include <Eigen/Core>

#include <algorithm>
#include <limits>
#include <optional>

namespace riw::slam::box_scene {

struct Box {
  Eigen::Vector3f lo, hi;
  bool contains(const Eigen::Vector3f& p, float pad) const {
    return (p.array() >= lo.array() - pad).all() && (p.array() <= hi.array() + pad).all();
  }
};

/// Ray/box entry distance (slab method), nullopt on a miss.
inline std::optional<float> hitBox(const Eigen::Vector3f& o, const Eigen::Vector3f& d, const Box& b) {
  float t0 = 0.f, t1 = std::numeric_limits<float>::infinity();
  for (int k = 0; k < 3; ++k) {
    const float inv = 1.f / d[k];
    float a = (b.lo[k] - o[k]) * inv, c = (b.hi[k] - o[k]) * inv;
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a), t1 = std::min(t1, c);
  }
  if (t0 > t1 || t0 <= 0.f) return std::nullopt;
  return t0;
}

}  // namespace riw::slam::box_scene
