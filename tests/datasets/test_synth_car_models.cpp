// Car models: every body type and style is a closed, outward-oriented mesh with real-world
// dimensions, tyres that (alone) touch the ground, slanted windscreens, glass above a body
// that narrows towards the roof; the paint and body-type distributions match a European
// street; generated scenes use all of it.
#include <gtest/gtest.h>
#include <riw/datasets/synth/car_models.hpp>
#include <riw/datasets/synth/generator.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <string>

namespace {

using namespace riw::synth;

const CarMaterials kMat{0, 1, 2, 3, 4, 5, 6, 7, 8};

std::vector<CarBody> allBodies() {
  std::vector<CarBody> b;
  for (int k = 0; k < kCarModelCount; ++k) b.push_back(static_cast<CarBody>(k));
  return b;
}

/// Real-world size envelopes (m, with mirrors) of common models (e.g. Polo / Golf, Passat /
/// 3-series, Tiguan / X3, Transporter / Vito); vans and trucks are capped at the traffic
/// planner's 5.1 m x 2.1 m footprint (real pickups and city box trucks reach ~5.4 m).
struct Envelope {
  float l0, l1, w0, w1, h0, h1;
};
Envelope envelope(CarBody b) {
  switch (b) {
    case CarBody::kSedan: return {4.3f, 5.0f, 1.7f, 2.1f, 1.35f, 1.55f};
    case CarBody::kHatchback: return {3.6f, 4.4f, 1.6f, 2.1f, 1.38f, 1.60f};
    case CarBody::kEstate: return {4.4f, 5.0f, 1.7f, 2.1f, 1.40f, 1.60f};
    case CarBody::kSuv: return {4.2f, 4.95f, 1.75f, 2.1f, 1.55f, 1.85f};
    case CarBody::kVan: return {4.6f, 5.1f, 1.85f, 2.1f, 1.80f, 2.10f};
    case CarBody::kTruck: return {4.8f, 5.1f, 1.8f, 2.1f, 1.70f, 2.65f};
  }
  return {};
}

Eigen::Vector3f lo(const Mesh& m) {
  Eigen::Vector3f v = m.vertices[0];
  for (const auto& p : m.vertices) v = v.cwiseMin(p);
  return v;
}
Eigen::Vector3f hi(const Mesh& m) {
  Eigen::Vector3f v = m.vertices[0];
  for (const auto& p : m.vertices) v = v.cwiseMax(p);
  return v;
}
Eigen::Vector3f faceNormal(const Mesh& m, size_t t) {
  const auto& tri = m.triangles[t];
  const Eigen::Vector3f a = m.vertices[static_cast<size_t>(tri[0])];
  return (m.vertices[static_cast<size_t>(tri[1])] - a).cross(m.vertices[static_cast<size_t>(tri[2])] - a);
}
Eigen::Vector3f centroid(const Mesh& m, size_t t) {
  const auto& tri = m.triangles[t];
  return (m.vertices[static_cast<size_t>(tri[0])] + m.vertices[static_cast<size_t>(tri[1])] +
          m.vertices[static_cast<size_t>(tri[2])]) / 3.0f;
}

/// Welds vertices by position (0.01 mm), then checks that every directed edge is matched by
/// exactly one opposite edge (closed, consistently oriented) and that every connected part
/// encloses a positive volume (normals point outwards). Returns the number of parts.
int checkClosedOutward(const Mesh& m, const std::string& what) {
  std::map<std::array<long, 3>, int> ids;
  std::vector<int> weld(m.vertices.size());
  for (size_t i = 0; i < m.vertices.size(); ++i) {
    const auto& v = m.vertices[i];
    const std::array<long, 3> key{std::lround(v.x() * 1e5f), std::lround(v.y() * 1e5f), std::lround(v.z() * 1e5f)};
    weld[i] = ids.emplace(key, static_cast<int>(ids.size())).first->second;
  }
  std::map<std::pair<int, int>, int> edges;
  std::vector<int> parent(ids.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[static_cast<size_t>(x)] != x) x = parent[static_cast<size_t>(x)] = parent[static_cast<size_t>(parent[static_cast<size_t>(x)])];
    return x;
  };
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    EXPECT_GT(faceNormal(m, t).norm(), 1e-9f) << what << ": degenerate triangle " << t;
    for (int k = 0; k < 3; ++k) {
      const int a = weld[static_cast<size_t>(m.triangles[t][k])], b = weld[static_cast<size_t>(m.triangles[t][(k + 1) % 3])];
      ++edges[{a, b}];
      parent[static_cast<size_t>(find(a))] = find(b);
    }
  }
  int bad = 0;
  for (const auto& [e, n] : edges)
    if (n != 1 || edges.count({e.second, e.first}) == 0 || edges.at({e.second, e.first}) != 1) ++bad;
  EXPECT_EQ(bad, 0) << what << ": open or inconsistently oriented edges";
  std::map<int, double> volume;  // divergence theorem: sum of a . (b x c) / 6 per part
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    const auto& tri = m.triangles[t];
    const Eigen::Vector3d a = m.vertices[static_cast<size_t>(tri[0])].cast<double>();
    const Eigen::Vector3d b = m.vertices[static_cast<size_t>(tri[1])].cast<double>();
    const Eigen::Vector3d c = m.vertices[static_cast<size_t>(tri[2])].cast<double>();
    volume[find(weld[static_cast<size_t>(tri[0])])] += a.dot(b.cross(c)) / 6.0;
  }
  for (const auto& [part, v] : volume) EXPECT_GT(v, 1e-7) << what << ": part " << part << " is inside out";
  return static_cast<int>(volume.size());
}

TEST(CarModels, EveryBodyTypeAndStyleIsClosedOutwardAndSmooth) {
  for (CarBody body : allBodies())
    for (int style = 0; style < carStyleCount(body); ++style)
      for (uint64_t seed : {1ull, 2ull}) {
        const Mesh m = makeCarModel(body, style, seed, kMat);
        const std::string what = std::string(carBodyName(body)) + " style " + std::to_string(style);
        EXPECT_EQ(m.name, carBodyName(body));
        ASSERT_EQ(m.triangle_material.size(), m.triangles.size()) << what;
        ASSERT_EQ(m.normals.size(), m.vertices.size()) << what;
        for (const auto& n : m.normals) ASSERT_NEAR(n.norm(), 1.0f, 1e-4f) << what;
        // Body, 4 tyres, lamps, plates, grille, mirrors: many closed parts, all outward.
        EXPECT_GE(checkClosedOutward(m, what), 12) << what;
        const std::set<uint16_t> used(m.triangle_material.begin(), m.triangle_material.end());
        for (uint16_t mat : {kMat.paint, kMat.glass, kMat.tyre, kMat.rim, kMat.headlight, kMat.taillight, kMat.trim, kMat.plate})
          EXPECT_EQ(used.count(mat), 1u) << what << " lacks material " << mat;
        EXPECT_EQ(used.count(kMat.cargo), body == CarBody::kTruck && style == 0 ? 1u : 0u) << what;
        EXPECT_LT(m.triangles.size(), 5000u) << what;  // cheap enough for 50+ cars per scene
      }
}

TEST(CarModels, DimensionsArePlausiblePerTypeAndVaryPerSeed) {
  for (CarBody body : allBodies()) {
    const Envelope e = envelope(body);
    const CarSizeRange r = carSizeRange(body);
    EXPECT_GE(r.length_min, e.l0);
    EXPECT_LE(r.length_max, e.l1);
    std::set<float> lengths;
    for (int style = 0; style < carStyleCount(body); ++style)
      for (uint64_t seed = 0; seed < 6; ++seed) {
        const Mesh m = makeCarModel(body, style, seed, kMat);
        const Eigen::Vector3f size = hi(m) - lo(m);
        const std::string what = std::string(carBodyName(body)) + " seed " + std::to_string(seed);
        EXPECT_GE(size.x(), e.l0) << what;
        EXPECT_LE(size.x(), e.l1) << what;  // also inside the planner's 5.1 m x 2.1 m footprint
        EXPECT_GE(size.y(), e.w0) << what;
        EXPECT_LE(size.y(), e.w1) << what;
        EXPECT_GE(size.z(), e.h0) << what;
        EXPECT_LE(size.z(), e.h1) << what;
        // Object frame: centred in x and y, standing on z = 0.
        EXPECT_NEAR(0.5f * (hi(m).x() + lo(m).x()), 0.0f, 0.02f) << what;
        EXPECT_NEAR(0.5f * (hi(m).y() + lo(m).y()), 0.0f, 1e-4f) << what;
        EXPECT_NEAR(m.center.z(), m.half_extent.z(), 1e-5f) << what;
        lengths.insert(size.x());
      }
    EXPECT_GE(lengths.size(), 5u) << carBodyName(body) << ": sizes should be drawn per seed";
  }
}

TEST(CarModels, OnlyTheTyresTouchTheGroundUnderEveryWheel) {
  for (CarBody body : allBodies())
    for (int style = 0; style < carStyleCount(body); ++style) {
      const Mesh m = makeCarModel(body, style, 7, kMat);
      EXPECT_NEAR(lo(m).z(), 0.0f, 1e-5f) << carBodyName(body);
      std::set<int> quadrants;
      for (size_t t = 0; t < m.triangles.size(); ++t)
        for (int k = 0; k < 3; ++k) {
          const Eigen::Vector3f& v = m.vertices[static_cast<size_t>(m.triangles[t][k])];
          if (v.z() >= 0.1f) continue;
          EXPECT_EQ(m.triangle_material[t], kMat.tyre) << carBodyName(body) << " at z " << v.z();
          if (v.z() < 1e-5f) quadrants.insert((v.x() > 0 ? 2 : 0) + (v.y() > 0 ? 1 : 0));
        }
      EXPECT_EQ(quadrants.size(), 4u) << carBodyName(body) << ": every wheel stands on the ground";
    }
}

TEST(CarModels, WindscreenSlantsAndTheRoofIsNarrowerThanTheBody) {
  for (CarBody body : allBodies()) {
    const Mesh m = makeCarModel(body, 0, 3, kMat);
    const float height = hi(m).z();
    float windscreen_area = 0, side_glass_area = 0, rear_glass_area = 0;
    Eigen::Vector3f windscreen_normal = Eigen::Vector3f::Zero();  // area-weighted
    for (size_t t = 0; t < m.triangles.size(); ++t) {
      if (m.triangle_material[t] != kMat.glass) continue;
      const Eigen::Vector3f n = faceNormal(m, t), c = centroid(m, t);
      const float area = 0.5f * n.norm();
      const Eigen::Vector3f u = n.normalized();
      EXPECT_GT(c.z(), 0.4f * height) << carBodyName(body) << ": glass below the belt";
      if (c.x() > 0 && std::abs(c.y()) < 0.3f) {
        windscreen_normal += 0.5f * n;
        windscreen_area += area;
      }
      if (std::abs(u.y()) > 0.8f) side_glass_area += area;
      if (u.x() < -0.3f) rear_glass_area += area;
    }
    // Windscreen: faces forward and up, its normal 30-70 deg above the horizontal (raked).
    const float elevation = std::atan2(windscreen_normal.z(), windscreen_normal.x()) * 180.0f / static_cast<float>(M_PI);
    EXPECT_GT(elevation, 30.0f) << carBodyName(body);
    EXPECT_LT(elevation, 70.0f) << carBodyName(body);
    EXPECT_GT(windscreen_area, 0.4f) << carBodyName(body);
    EXPECT_GT(side_glass_area, 0.4f) << carBodyName(body);
    if (body != CarBody::kTruck) {
      EXPECT_GT(rear_glass_area, 0.15f) << carBodyName(body);
    }
    // Tumblehome: the greenhouse top is narrower than the body at the doors (a slab of the
    // cabin; the box truck's cab is ahead of its cargo box).
    const float xc = body == CarBody::kTruck ? 0.6f : 0.0f;
    float slab_top = 0;
    for (const auto& v : m.vertices)
      if (std::abs(v.x() - xc) < 0.3f) slab_top = std::max(slab_top, v.z());
    float roof_y = 0, body_y = 0;
    for (const auto& v : m.vertices) {
      if (std::abs(v.x() - xc) >= 0.3f) continue;
      if (v.z() > slab_top - 0.05f) roof_y = std::max(roof_y, std::abs(v.y()));
      if (v.z() > 0.45f && v.z() < 0.8f) body_y = std::max(body_y, std::abs(v.y()));
    }
    ASSERT_GT(body_y, 0.8f) << carBodyName(body);
    EXPECT_LT(roof_y, body_y - 0.05f) << carBodyName(body);
  }
}

TEST(CarPaints, FollowTheColourPopularityOfEuropeanFleets) {
  constexpr int kDraws = 4000;
  int achromatic = 0, red_or_blue = 0, bright = 0, metallic = 0;
  std::set<std::string> families;
  for (uint64_t seed = 0; seed < kDraws; ++seed) {
    const CarPaint p = sampleCarPaint(seed * 7919 + 13);
    families.insert(p.family);
    metallic += p.metallic ? 1 : 0;
    const Eigen::Vector3f& a = p.albedo;
    ASSERT_GT(a.minCoeff(), 0.0f);
    ASSERT_LT(a.maxCoeff(), 1.0f);
    const float sat = (a.maxCoeff() - a.minCoeff()) / a.maxCoeff();
    if (sat < 0.25f) ++achromatic;
    else if (a.z() > 1.8f * a.x() || a.x() > 4.0f * a.z()) ++red_or_blue;
    if (sat > 0.6f && a.maxCoeff() > 0.35f && a.y() > 0.25f * a.maxCoeff() && a.x() + a.y() > 2.5f * a.z())
      ++bright;  // yellow, orange, bright green
    if (std::string(p.family) == "white") {
      EXPECT_GT(a.minCoeff(), 0.55f);
    }
    if (std::string(p.family) == "black") {
      EXPECT_LT(a.maxCoeff(), 0.06f);
    }
  }
  EXPECT_GT(achromatic, kDraws * 60 / 100);  // white, black, grey, silver: ~3/4 of cars
  EXPECT_LT(achromatic, kDraws * 85 / 100);
  EXPECT_GT(red_or_blue, kDraws * 10 / 100);
  EXPECT_LT(red_or_blue, kDraws * 30 / 100);
  EXPECT_GT(bright, kDraws * 3 / 1000);  // a few bright colours
  EXPECT_LT(bright, kDraws * 5 / 100);
  EXPECT_GT(metallic, kDraws * 3 / 10);
  EXPECT_LT(metallic, kDraws * 8 / 10);
  EXPECT_GE(families.size(), 15u);
}

TEST(CarPaints, BodyTypesFollowAStreetMix) {
  std::array<int, kCarModelCount> n{};
  for (uint64_t seed = 0; seed < 3000; ++seed) ++n[static_cast<size_t>(sampleCarBody(seed))];
  for (int k = 0; k < kCarModelCount; ++k) {
    EXPECT_GT(n[static_cast<size_t>(k)], 3000 * 4 / 100) << carBodyName(static_cast<CarBody>(k));
    EXPECT_LT(n[static_cast<size_t>(k)], 3000 * 35 / 100) << carBodyName(static_cast<CarBody>(k));
  }
  // Passenger cars dominate; vans and trucks are the rarest.
  const int cars = n[0] + n[1] + n[2] + n[3];
  EXPECT_GT(cars, 3000 * 3 / 4);
  EXPECT_LT(n[static_cast<size_t>(CarBody::kTruck)], n[static_cast<size_t>(CarBody::kHatchback)]);
}

TEST(CarPaints, GeneratedScenesDrawEveryBodyTypeAndManyColours) {
  std::set<std::string> bodies;
  std::set<std::string> colours;
  size_t cars = 0;
  for (uint64_t seed : {3ull, 4ull}) {
    ScenarioConfig c;
    c.frames = 2;
    c.seed = seed;
    c.parked = 60;
    const Scene s = generateScene(c);
    for (const SceneObject& o : s.objects) {
      if (o.instance_id == 0) continue;
      ++cars;
      const Mesh& m = s.meshes[o.mesh];
      bodies.insert(m.name);
      EXPECT_FALSE(m.normals.empty()) << m.name;
      colours.insert(std::to_string(std::lround(o.tint.x() * 1e4f)) + "," + std::to_string(std::lround(o.tint.z() * 1e4f)));
    }
  }
  EXPECT_EQ(bodies.size(), static_cast<size_t>(kCarModelCount));
  EXPECT_GT(colours.size(), cars * 9 / 10);  // per-car jittered paint: nearly all distinct
}

}  // namespace
