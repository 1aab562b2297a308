#include "mesh_builder.hpp"

#include <cmath>
#include <map>
#include <vector>

namespace riw::synth {

uint32_t MeshBuilder::vertex(const Eigen::Vector3f& v) {
  mesh_.vertices.push_back(v);
  return static_cast<uint32_t>(mesh_.vertices.size() - 1);
}

void MeshBuilder::triangle(uint32_t a, uint32_t b, uint32_t c, uint16_t material) {
  mesh_.triangles.emplace_back(static_cast<int>(a), static_cast<int>(b), static_cast<int>(c));
  mesh_.triangle_material.push_back(material);
}

void MeshBuilder::quad(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                       const Eigen::Vector3f& d, uint16_t material) {
  const uint32_t ia = vertex(a), ib = vertex(b), ic = vertex(c), id = vertex(d);
  triangle(ia, ib, ic, material);
  triangle(ia, ic, id, material);
}

void MeshBuilder::hexahedron(const std::array<Eigen::Vector3f, 8>& c, const std::array<uint16_t, 6>& m) {
  quad(c[0], c[3], c[2], c[1], m[0]);
  quad(c[4], c[5], c[6], c[7], m[1]);
  quad(c[0], c[1], c[5], c[4], m[2]);
  quad(c[1], c[2], c[6], c[5], m[3]);
  quad(c[2], c[3], c[7], c[6], m[4]);
  quad(c[3], c[0], c[4], c[7], m[5]);
}

void MeshBuilder::box(const Eigen::Vector3f& center, const Eigen::Vector3f& half, float yaw, uint16_t material) {
  const float cy = std::cos(yaw), sy = std::sin(yaw);
  auto corner = [&](float sx, float syy, float sz) {
    const float x = sx * half.x(), y = syy * half.y();
    return Eigen::Vector3f(center.x() + cy * x - sy * y, center.y() + sy * x + cy * y, center.z() + sz * half.z());
  };
  hexahedron({corner(-1, -1, -1), corner(1, -1, -1), corner(1, 1, -1), corner(-1, 1, -1), corner(-1, -1, 1),
              corner(1, -1, 1), corner(1, 1, 1), corner(-1, 1, 1)},
             {material, material, material, material, material, material});
}

void MeshBuilder::cylinder(const Eigen::Vector3f& base, const Eigen::Vector3f& axis, float radius, int segments,
                           uint16_t material) {
  const Eigen::Vector3f a = axis.normalized();
  const Eigen::Vector3f u = (std::abs(a.z()) < 0.9f ? a.cross(Eigen::Vector3f::UnitZ()) : a.cross(Eigen::Vector3f::UnitX())).normalized();
  const Eigen::Vector3f v = a.cross(u);
  const Eigen::Vector3f top = base + axis;
  const uint32_t cb = vertex(base), ct = vertex(top);
  std::vector<uint32_t> bot(segments), up(segments);
  for (int i = 0; i < segments; ++i) {
    const float ang = 6.2831853f * static_cast<float>(i) / static_cast<float>(segments);
    const Eigen::Vector3f r = radius * (std::cos(ang) * u + std::sin(ang) * v);
    bot[i] = vertex(base + r);
    up[i] = vertex(top + r);
  }
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    triangle(bot[i], bot[j], up[j], material);
    triangle(bot[i], up[j], up[i], material);
    triangle(cb, bot[j], bot[i], material);
    triangle(ct, up[i], up[j], material);
  }
}

void MeshBuilder::blob(const Eigen::Vector3f& center, const Eigen::Vector3f& radii, int subdivisions, float jitter,
                       Rng& rng, uint16_t material) {
  std::vector<Eigen::Vector3f> v = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  std::vector<Eigen::Vector3i> f = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                    {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::make_pair(std::min(a, b), std::max(a, b));
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      mid[key] = static_cast<int>(v.size() - 1);
      return static_cast<int>(v.size() - 1);
    };
    std::vector<Eigen::Vector3i> nf;
    for (const auto& t : f) {
      const int a = midpoint(t[0], t[1]), b = midpoint(t[1], t[2]), c = midpoint(t[2], t[0]);
      nf.push_back({t[0], a, c});
      nf.push_back({t[1], b, a});
      nf.push_back({t[2], c, b});
      nf.push_back({a, b, c});
    }
    f.swap(nf);
  }
  std::vector<uint32_t> ids(v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    const float r = 1.0f + jitter * static_cast<float>(rng.uniform(-1, 1));
    ids[i] = vertex(center + r * v[i].cwiseProduct(radii));
  }
  for (const auto& t : f) triangle(ids[t[0]], ids[t[1]], ids[t[2]], material);
}

void MeshBuilder::ribbon(const RoadPath& path, double s0, double s1, double l0, double l1, float z, double step,
                         uint16_t material) {
  if (s1 <= s0) return;
  const int n = std::max(1, static_cast<int>(std::ceil((s1 - s0) / step)));
  Eigen::Vector2d pa0 = path.at(s0).offset(l0), pb0 = path.at(s0).offset(l1);
  for (int i = 1; i <= n; ++i) {
    const PathPoint p = path.at(s0 + (s1 - s0) * i / n);
    const Eigen::Vector2d pa1 = p.offset(l0), pb1 = p.offset(l1);
    quad({float(pa0.x()), float(pa0.y()), z}, {float(pa1.x()), float(pa1.y()), z}, {float(pb1.x()), float(pb1.y()), z},
         {float(pb0.x()), float(pb0.y()), z}, material);
    pa0 = pa1;
    pb0 = pb1;
  }
}

void MeshBuilder::wall(const RoadPath& path, double s0, double s1, double l, float z0, float z1, double step,
                       uint16_t material) {
  if (s1 <= s0) return;
  const int n = std::max(1, static_cast<int>(std::ceil((s1 - s0) / step)));
  Eigen::Vector2d a = path.at(s0).offset(l);
  for (int i = 1; i <= n; ++i) {
    const Eigen::Vector2d b = path.at(s0 + (s1 - s0) * i / n).offset(l);
    quad({float(a.x()), float(a.y()), z0}, {float(b.x()), float(b.y()), z0}, {float(b.x()), float(b.y()), z1},
         {float(a.x()), float(a.y()), z1}, material);
    a = b;
  }
}

void finalizeBounds(Mesh& mesh) {
  if (mesh.vertices.empty()) return;
  Eigen::Vector3f lo = mesh.vertices[0], hi = mesh.vertices[0];
  for (const auto& v : mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  mesh.center = 0.5f * (lo + hi);
  mesh.half_extent = 0.5f * (hi - lo);
}

}  // namespace riw::synth
