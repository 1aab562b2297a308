#pragma once
// Axis-aligned boxes and ray casting against them, for the map-cleaning tests' constructed
// scenes (moved, appearing and platoon boxes seen by an HDL-64E-like scan).
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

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

/// An HDL-64E-like scan (64 beams from +2 to -24.8 deg, 0.17 deg azimuth) of the boxes, and of
/// the road z = 0 when `road`, from a sensor 1.73 m above the road at (x, 0); sensor frame.
inline PointCloud castScan(float x, const std::vector<Box>& boxes, bool road = true) {
  const Eigen::Vector3f o(x, 0.f, 1.73f);
  PointCloud scan;
  for (int beam = 0; beam < 64; ++beam) {
    const float el = static_cast<float>((2.0 - beam * 26.8 / 63) * M_PI / 180);
    for (float az = -180.f; az < 180.f; az += 0.17f) {
      const float a = static_cast<float>(az * M_PI / 180);
      const Eigen::Vector3f d(std::cos(el) * std::cos(a), std::cos(el) * std::sin(a), std::sin(el));
      float t = road && d.z() < 0.f ? -o.z() / d.z() : std::numeric_limits<float>::infinity();
      for (const Box& b : boxes)
        if (const auto h = hitBox(o, d, b)) t = std::min(t, *h);
      if (t < 80.f) scan.push(t * d, 1.f);
    }
  }
  return scan;
}

/// The sensor pose of castScan(x, ...).
inline SE3 poseAt(float x) { return SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(x, 0.0, 1.73)); }

/// The points of a scan cast at x = 0 (castScan(0, ...)) on `world_box`, above the road's lowest
/// 0.23 m.
inline std::vector<uint32_t> pointsOnBox(const PointCloud& scan, const Box& world_box) {
  std::vector<uint32_t> out;
  for (uint32_t i = 0; i < scan.size(); ++i)
    if (world_box.contains(scan.xyz[i] + Eigen::Vector3f(0.f, 0.f, 1.73f), 0.05f) && scan.xyz[i].z() > -1.5f)
      out.push_back(i);
  return out;
}

/// A street: walls on both sides with doorways, a wall across the end, parked boxes.
inline std::vector<Box> street() {
  return {Box{{-30.f, 7.f, 0.f}, {-5.f, 7.5f, 6.f}},  Box{{-3.f, 7.f, 0.f}, {25.f, 7.5f, 8.f}},
          Box{{-30.f, -8.f, 0.f}, {10.f, -7.5f, 5.f}}, Box{{12.f, -8.f, 0.f}, {30.f, -7.5f, 7.f}},
          Box{{35.f, -20.f, 0.f}, {36.f, 20.f, 10.f}},  Box{{5.f, 3.f, 0.f}, {9.f, 5.f, 1.5f}},
          Box{{-12.f, -5.f, 0.f}, {-8.f, -3.f, 1.6f}},  Box{{18.f, -6.f, 0.f}, {19.f, -5.f, 3.f}}};
}

}  // namespace riw::slam::box_scene
