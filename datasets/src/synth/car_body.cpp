#include "car_body.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace riw::synth {
namespace {

constexpr int kHalfRing = 15;                 // cross-section points P0 (floor centre) .. P14 (roof centre)
constexpr int kRing = 2 * (kHalfRing - 1);    // closed ring: left half, then the mirrored right half
constexpr float kSqrtHalf = 0.70710678f;

/// Elliptic end rounding: 0 at distance `len` from the end or more, 1 at the end.
float endCut(float d, float len) {
  if (len <= 0 || d >= len) return 0.0f;
  const float u = 1.0f - std::max(d, 0.0f) / len;
  return 1.0f - std::sqrt(std::max(0.0f, 1.0f - u * u));
}

/// Left half of the cross-section, P0 .. P14 (y >= 0), bottom centre round to top centre.
std::array<Eigen::Vector2f, kHalfRing> halfRing(const Section& s, float wheelhouse) {
  const float gh = std::max(s.top - s.shoulder, 0.01f);  // greenhouse height
  const float crown = std::min(0.025f, 0.25f * gh);
  const float edge = s.top - crown;                       // roof (or bonnet) edge height
  const float ledge = 0.02f;                              // glass sits inboard of the body side
  const float y_glass = s.half_width - ledge;
  const float y_roof = y_glass - s.tumblehome * (edge - s.shoulder);
  const float rr = std::min({0.10f, 0.45f * (edge - s.shoulder), 0.3f * y_roof});  // roof edge radius
  const float rb = std::min(0.06f, 0.3f * (s.shoulder - s.sill));                  // lower corner radius
  const float y_in = std::max(0.05f, s.half_width - wheelhouse);
  const float z_side = 0.5f * (s.sill + rb + s.shoulder);
  const float z_glass0 = s.shoulder + std::min(0.003f, 0.1f * gh);
  return {{{0.0f, s.floor},
           {y_in, s.floor},
           {y_in, s.sill},
           {s.half_width - rb, s.sill},
           {s.half_width - rb * (1 - kSqrtHalf), s.sill + rb * (1 - kSqrtHalf)},
           {s.half_width, s.sill + rb},
           {s.half_width + 0.01f, z_side},  // slight bulge of the doors
           {s.half_width, s.shoulder},
           {y_glass, z_glass0},
           {0.5f * (y_glass + y_roof) + 0.006f, 0.5f * (z_glass0 + edge - rr)},
           {y_roof, edge - rr},
           {y_roof - rr * (1 - kSqrtHalf), edge - rr * (1 - kSqrtHalf)},
           {y_roof - rr, edge},
           {0.5f * (y_roof - rr), s.top - 0.25f * crown},
           {0.0f, s.top}}};
}

/// Left-half segment kind of ring segment r -> r + 1 (0 .. 13, see cellMaterial).
int segmentKind(int r) { return r < kHalfRing - 1 ? r : kRing - 1 - r; }
/// Ring index -> left-half point index.
int halfIndex(int r) { return r < kHalfRing ? r : kRing - r; }
/// Sharp folds of the section: wheel-house step and the glass ledge.
bool ringCrease(int r) {
  const int j = halfIndex(r);
  return j == 1 || j == 2 || j == 7 || j == 8;
}

bool inAny(const std::vector<Interval>& v, float x) {
  return std::any_of(v.begin(), v.end(), [&](const Interval& i) { return i.contains(x); });
}

uint16_t cellMaterial(const CarBodySpec& s, const CarMaterials& m, int kind, float x, float z, float floor) {
  const uint16_t body = s.cargo_box.contains(x) ? m.cargo : m.paint;
  const bool glass_x = inAny(s.side_glass, x);
  // The lowest 15 cm of the bumpers are a black valance, as on most cars.
  const bool valance = 0.5f * s.length - std::abs(x) < 0.3f && z < floor + 0.15f;
  switch (kind) {
    case 0: case 1: case 2: return m.trim;                        // floor, wheel house, sill bottom
    case 3: case 4: return s.cladding > 0 || valance ? m.trim : body;  // lower corner
    case 5: case 6: return z < s.cladding || valance ? m.trim : body;  // doors / bumpers
    case 7: return glass_x ? m.trim : body;                        // window seal ledge
    case 8: case 9: return glass_x ? m.glass : body;               // side windows or pillars
    case 10: case 11: return body;                                 // roof edge, A/C pillars
    default:
      if (s.windscreen.contains(x) || s.rear_window.contains(x)) return m.glass;
      return s.bed_cover.contains(x) ? m.trim : body;
  }
}

/// Loft stations: material boundaries, creases and the arch edges exactly; then, where they
/// are not closer than a minimum spacing to a kept station, the end rounding, the profile
/// bends, the wheel arches and a coarse uniform grid (fewer triangles on flat panels).
std::vector<float> stations(const CarBodySpec& s) {
  const float hl = 0.5f * s.length;
  std::vector<float> kept;
  auto add = [&](float x, float spacing) {
    x = std::clamp(x, -hl, hl);
    const auto it = std::lower_bound(kept.begin(), kept.end(), x);
    if (it != kept.end() && *it - x < spacing) return;
    if (it != kept.begin() && x - *(it - 1) < spacing) return;
    kept.insert(it, x);
  };
  constexpr float kExact = 0.004f;
  add(-hl, kExact);
  add(hl, kExact);
  for (float c : s.creases) add(c, kExact);
  auto interval = [&](const Interval& i) {
    if (i.empty()) return;
    add(i.x0, kExact);
    add(i.x1, kExact);
  };
  for (const Interval& i : s.side_glass) interval(i);
  for (const Interval* i : {&s.windscreen, &s.rear_window, &s.bed_cover, &s.cargo_box}) interval(*i);
  add(hl - 0.3f, kExact);  // valance boundaries
  add(-hl + 0.3f, kExact);
  for (const WheelSpec& w : s.wheels) {
    const float ra = w.radius + 0.05f;
    for (float d : {-ra - 0.02f, -ra, ra, ra + 0.02f}) add(w.x + d, kExact);
  }
  for (float f : {0.04f, 0.12f, 0.25f, 0.45f, 0.7f, 1.0f}) {
    add(hl - f * std::max(s.front_round, s.edge_round), 0.012f);
    add(-hl + f * std::max(s.rear_round, s.edge_round), 0.012f);
  }
  for (const RoundedProfile* p : {&s.top, &s.shoulder, &s.floor, &s.half_width})
    for (float v : p->keyStations()) add(v, 0.03f);
  for (const WheelSpec& w : s.wheels)
    for (int k = 1; k < 8; ++k) add(w.x + (w.radius + 0.05f) * std::cos(static_cast<float>(M_PI) * k / 8.0f), 0.03f);
  for (float v = -hl; v < hl; v += 0.05f) add(v, 0.18f);
  return kept;
}

}  // namespace

RoundedProfile::RoundedProfile(std::vector<ProfilePoint> points) : p_(std::move(points)) {
  for (size_t i = 0; i < p_.size(); ++i) {
    if (i == 0 || i + 1 == p_.size()) {
      p_[i].radius = 0;
      continue;
    }
    p_[i].radius = std::min({p_[i].radius, 0.5f * (p_[i].x - p_[i - 1].x), 0.5f * (p_[i + 1].x - p_[i].x)});
  }
}

float RoundedProfile::linear(float x) const {
  if (x <= p_.front().x) return p_.front().z;
  for (size_t i = 1; i < p_.size(); ++i)
    if (x <= p_[i].x) return p_[i - 1].z + (p_[i].z - p_[i - 1].z) * (x - p_[i - 1].x) / (p_[i].x - p_[i - 1].x);
  return p_.back().z;
}

float RoundedProfile::at(float x) const {
  if (p_.empty()) return 0.0f;
  for (size_t i = 1; i + 1 < p_.size(); ++i) {
    const float r = p_[i].radius;
    if (r <= 0 || std::abs(x - p_[i].x) >= r) continue;
    // Quadratic Bezier A -> corner -> C with A, C at +-r along x: x(t) is linear in t.
    const float t = (x - (p_[i].x - r)) / (2 * r);
    const float a = linear(p_[i].x - r), c = linear(p_[i].x + r);
    return (1 - t) * (1 - t) * a + 2 * t * (1 - t) * p_[i].z + t * t * c;
  }
  return linear(x);
}

std::vector<float> RoundedProfile::keyStations() const {
  std::vector<float> x;
  for (const ProfilePoint& p : p_) {
    x.push_back(p.x);
    if (p.radius > 0)
      for (float f : {-1.0f, -0.5f, 0.5f, 1.0f}) x.push_back(p.x + f * p.radius);
  }
  return x;
}

Section sectionAt(const CarBodySpec& s, float x) {
  const float hl = 0.5f * s.length;
  const float df = hl - x, dr = x + hl;
  Section out;
  out.x = x;
  out.half_width = s.half_width.at(x) - s.front_inset * endCut(df, s.front_round) - s.rear_inset * endCut(dr, s.rear_round);
  const float edge = endCut(std::min(df, dr), s.edge_round);  // rounds the top and bottom edges of the ends
  out.top = s.top.at(x) - 0.6f * s.edge_round * edge;
  out.shoulder = std::min(s.shoulder.at(x) - 0.6f * s.edge_round * edge, out.top - 0.01f);
  out.floor = s.floor.at(x) + 0.5f * s.edge_round * edge;
  float sill = out.floor + 0.02f;
  const float sill0 = sill;
  for (const WheelSpec& w : s.wheels) {
    const float ra = w.radius + 0.05f, dx = std::abs(x - w.x);  // arch: circle around the axle
    if (dx < ra) sill = std::max(sill, w.radius + std::sqrt(ra * ra - dx * dx));
    else if (dx < ra + 0.02f) sill = std::max(sill, w.radius + (sill0 - w.radius) * (dx - ra) / 0.02f);
  }
  out.sill = std::min(sill, out.shoulder - 0.08f);
  out.tumblehome = s.cargo_box.contains(x) ? 0.0f : s.tumblehome;
  return out;
}

void addLoftedBody(MeshBuilder& b, const CarBodySpec& s, const CarMaterials& m) {
  float wheel_width = 0.2f;
  for (const WheelSpec& w : s.wheels) wheel_width = std::max(wheel_width, w.width);
  const float wheelhouse = wheel_width + 0.1f;
  const std::vector<float> xs = stations(s);
  const size_t n = xs.size();
  std::vector<std::array<Eigen::Vector3f, kRing>> rings(n);
  std::vector<Section> secs(n);
  for (size_t i = 0; i < n; ++i) {
    secs[i] = sectionAt(s, xs[i]);
    const auto half = halfRing(secs[i], wheelhouse);
    for (int r = 0; r < kRing; ++r) {
      const Eigen::Vector2f q = half[static_cast<size_t>(halfIndex(r))];
      rings[i][static_cast<size_t>(r)] = {xs[i], r < kHalfRing ? q.x() : -q.x(), q.y()};
    }
  }
  // Vertices: per station one set (two at creases: before / after), per ring point one slot
  // (two at ring creases: below / above), so shared slots are smoothed together.
  auto isCrease = [&](size_t i) {
    return std::any_of(s.creases.begin(), s.creases.end(), [&](float c) { return std::abs(c - xs[i]) < 0.003f; });
  };
  std::vector<std::array<std::array<std::array<uint32_t, 2>, kRing>, 2>> vid(n);
  for (size_t i = 0; i < n; ++i)
    for (int side = 0; side < 2; ++side) {
      if (side == 1 && !isCrease(i)) {
        vid[i][1] = vid[i][0];
        continue;
      }
      for (int r = 0; r < kRing; ++r) {
        const Eigen::Vector3f& p = rings[i][static_cast<size_t>(r)];
        const uint32_t lo = b.vertex(p);
        vid[i][side][static_cast<size_t>(r)] = {lo, ringCrease(r) ? b.vertex(p) : lo};
      }
    }
  for (size_t i = 0; i + 1 < n; ++i) {
    const float xm = 0.5f * (xs[i] + xs[i + 1]);
    const float floor = s.floor.at(xm);
    for (int r = 0; r < kRing; ++r) {
      const int r1 = (r + 1) % kRing;
      const uint32_t a = vid[i][1][static_cast<size_t>(r)][1], bb = vid[i][1][static_cast<size_t>(r1)][0];
      const uint32_t c = vid[i + 1][0][static_cast<size_t>(r1)][0], d = vid[i + 1][0][static_cast<size_t>(r)][1];
      const float zm = 0.25f * (rings[i][static_cast<size_t>(r)].z() + rings[i][static_cast<size_t>(r1)].z() +
                                rings[i + 1][static_cast<size_t>(r)].z() + rings[i + 1][static_cast<size_t>(r1)].z());
      const uint16_t mat = cellMaterial(s, m, segmentKind(r), xm, zm, floor);
      b.triangle(a, bb, c, mat);
      b.triangle(a, c, d, mat);
    }
  }
  // Flat end caps (own vertices: a sharp edge), fanned from the middle of the section.
  for (int end = 0; end < 2; ++end) {
    const size_t i = end == 0 ? 0 : n - 1;
    const Section& sec = secs[i];
    const uint16_t mat = s.cargo_box.contains(sec.x + (end == 0 ? 0.01f : -0.01f)) ? m.cargo : m.paint;
    const uint32_t centre = b.vertex({sec.x, 0.0f, 0.5f * (sec.floor + sec.top)});
    std::array<uint32_t, kRing> ring{};
    for (int r = 0; r < kRing; ++r) ring[static_cast<size_t>(r)] = b.vertex(rings[i][static_cast<size_t>(r)]);
    for (int r = 0; r < kRing; ++r) {
      const uint32_t p = ring[static_cast<size_t>(r)], q = ring[static_cast<size_t>((r + 1) % kRing)];
      if (end == 0) b.triangle(centre, q, p, mat);  // rear: normal -x
      else b.triangle(centre, p, q, mat);           // front: normal +x
    }
  }
}

void addWheel(MeshBuilder& b, const Eigen::Vector3f& centre, float outward_sign, float radius, float width,
              const CarMaterials& m) {
  struct P {
    float rho, axial;
    bool crease;
    uint16_t next_material;  // material of the segment to the next point
  };
  const float r = radius, h = 0.5f * width, c = std::min(0.04f, 0.25f * width), rim = 0.58f * radius;
  const float recess = 0.025f;
  // Lathe profile from the inner hub round the tread to the outer hub (axial + = outward).
  const std::vector<P> profile = {
      {0.0f, -h, false, m.tyre},         {r - c, -h, false, m.tyre},     {r - 0.3f * c, -h + 0.3f * c, false, m.tyre},
      {r, -h + c, false, m.tyre},        {r, h - c, false, m.tyre},      {r - 0.3f * c, h - 0.3f * c, false, m.tyre},
      {r - c, h, false, m.tyre},         {rim, h, true, m.rim},          {0.92f * rim, h - recess, true, m.rim},
      {0.0f, h - 0.6f * recess, false, m.rim}};
  constexpr int kSegments = 16;
  const Eigen::Vector3f axis(0.0f, outward_sign, 0.0f);
  const bool flip = outward_sign < 0;  // (x, z, +y) is left-handed: the +y wheel keeps the order
  // ring[k][side][i]: vertex of profile point k at angle i; side 0 for the segment before k, 1 after.
  std::vector<std::array<std::array<uint32_t, kSegments>, 2>> ring(profile.size());
  for (size_t k = 0; k < profile.size(); ++k) {
    const P& p = profile[k];
    for (int side = 0; side < 2; ++side) {
      if (side == 1 && !p.crease) {
        ring[k][1] = ring[k][0];
        continue;
      }
      if (p.rho <= 0) {
        ring[k][static_cast<size_t>(side)].fill(b.vertex(centre + p.axial * axis));
        continue;
      }
      for (int i = 0; i < kSegments; ++i) {
        // Vertex 0 at the bottom (theta = -90 deg), so the tyre touches z = 0 exactly.
        const double th = -M_PI / 2 + 2 * M_PI * i / kSegments;
        const Eigen::Vector3f radial(static_cast<float>(std::cos(th)), 0.0f, static_cast<float>(std::sin(th)));
        ring[k][static_cast<size_t>(side)][static_cast<size_t>(i)] = b.vertex(centre + p.axial * axis + p.rho * radial);
      }
    }
  }
  auto tri = [&](uint32_t a, uint32_t bb, uint32_t cc, uint16_t mat) {
    if (flip) b.triangle(a, cc, bb, mat);
    else b.triangle(a, bb, cc, mat);
  };
  for (size_t k = 0; k + 1 < profile.size(); ++k) {
    const uint16_t mat = profile[k].next_material;
    for (int i = 0; i < kSegments; ++i) {
      const size_t i0 = static_cast<size_t>(i), i1 = static_cast<size_t>((i + 1) % kSegments);
      const uint32_t a = ring[k][1][i0], d = ring[k][1][i1], bb = ring[k + 1][0][i0], cc = ring[k + 1][0][i1];
      if (profile[k].rho <= 0) tri(a, bb, cc, mat);
      else if (profile[k + 1].rho <= 0) tri(a, bb, d, mat);
      else {
        tri(a, bb, cc, mat);
        tri(a, cc, d, mat);
      }
    }
  }
}

void computeVertexNormals(Mesh& mesh) {
  mesh.normals.assign(mesh.vertices.size(), Eigen::Vector3f::Zero());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3f& a = mesh.vertices[static_cast<size_t>(t[0])];
    const Eigen::Vector3f n = (mesh.vertices[static_cast<size_t>(t[1])] - a).cross(mesh.vertices[static_cast<size_t>(t[2])] - a);
    for (int k = 0; k < 3; ++k) mesh.normals[static_cast<size_t>(t[k])] += n;  // |n| = 2 area: area weights
  }
  for (Eigen::Vector3f& n : mesh.normals) n = n.norm() > 0 ? n.normalized() : Eigen::Vector3f::UnitZ();
}

}  // namespace riw::synth
