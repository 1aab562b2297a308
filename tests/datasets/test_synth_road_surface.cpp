// The ground of the synthetic world against its formulas: the elevation field's grade budget
// and gradient, the carriageway's cross-fall (z = h - w(s) camber |l|), its fade inside
// crossings, the kerb step and the sidewalk's fall, and vehicles standing on the surface with
// the road's pitch and roll. Then the generated scenes: cars and the ego stand on the road
// mesh (ray cast from above), and the ground-truth poses carry height and attitude changes.
#include <gtest/gtest.h>
#include <riw/datasets/synth/generator.hpp>
#include <riw/datasets/synth/renderer.hpp>

#include <algorithm>
#include <cmath>

#include "../../datasets/src/synth/road_surface.hpp"  // internal: the surface formulas

namespace {

using namespace riw;
using namespace riw::synth;

/// A field that is a plane of gradient g near the origin: one wave of 10^8 m wavelength,
/// sin(k x) = k x to 1e-11 within a few hundred metres.
ElevationField planeField(const Eigen::Vector2d& g) {
  ElevationField f;
  const double k = 2 * M_PI / 1e8;
  f.addWave(k * g.normalized(), g.norm() / k, 0.0);
  return f;
}

Road straightRoad(double length = 400, int lanes = 1) {
  RoadPath p({0.0, 0.0}, 0.0);
  p.straight(length);
  Road r(p);
  r.lanes = lanes;
  r.lane_width = 3.5;
  r.parking_width = 2.0;
  r.sidewalk_width = 3.0;
  r.kerb_height = 0.13;
  return r;
}

SurfaceParams smooth(double camber) {
  SurfaceParams p;
  p.camber = camber;
  p.roughness = 0.0;
  p.terrain_relief = 0.0;
  return p;
}

TEST(SynthRoadSurface, ElevationFieldKeepsItsGradeBudgetAndItsGradientIsExact) {
  Rng rng(3);
  const ElevationField f(rng, 0.04, 200, 500, 3);
  EXPECT_NEAR(f.maxGrade(), 0.04, 1e-12);
  double steepest = 0;
  for (double x = -300; x <= 300; x += 7.3)
    for (double y = -300; y <= 300; y += 11.1) {
      const Eigen::Vector2d p(x, y), g = f.gradient(p);
      steepest = std::max(steepest, g.norm());
      const double e = 1e-3;  // central differences
      EXPECT_NEAR(g.x(), (f.height(p + Eigen::Vector2d(e, 0)) - f.height(p - Eigen::Vector2d(e, 0))) / (2 * e), 1e-8);
      EXPECT_NEAR(g.y(), (f.height(p + Eigen::Vector2d(0, e)) - f.height(p - Eigen::Vector2d(0, e))) / (2 * e), 1e-8);
    }
  EXPECT_LE(steepest, 0.04 + 1e-12);
  EXPECT_GT(steepest, 0.015);  // real hills, not a flat world
}

TEST(SynthRoadSurface, CarriagewayHasTheCrossFallOfItsCamber) {
  Rng rng(5);
  const RoadSurface surf(ElevationField(rng, 0.03, 200, 400, 3), smooth(0.02), 1);
  const Road r = straightRoad();
  const double chw = r.carriageHalfWidth();  // 5.5 m
  for (double s : {20.0, 150.0, 333.0})
    for (double l : {-8.0, -5.5, -3.0, -0.4, 0.0, 1.75, 5.5, 7.0}) {
      const Eigen::Vector2d q = r.path.at(s).offset(l);
      const double expected = surf.elevation(q) - 0.02 * std::min(std::abs(l), chw);
      EXPECT_NEAR(surf.carriageHeight(r, s, l), expected, 1e-12) << "s " << s << " l " << l;
      EXPECT_NEAR(surf.roadHeight(r, s, l), expected, 1e-12);  // no roughness configured
    }
  // The kerb: a 13 cm step at the edge, then the sidewalk rises 1.5 % away from the road.
  EXPECT_NEAR(surf.sidewalkHeight(r, 100, -chw) - surf.carriageHeight(r, 100, -chw), 0.13, 1e-12);
  const Eigen::Vector2d a = r.path.at(100).offset(chw), b = r.path.at(100).offset(chw + 2);
  EXPECT_NEAR(surf.sidewalkHeight(r, 100, chw + 2) - surf.sidewalkHeight(r, 100, chw) - (surf.elevation(b) - surf.elevation(a)),
              0.015 * 2, 1e-12);
}

TEST(SynthRoadSurface, RoughnessIsBoundedAndTheSameForEveryRoadAtAPoint) {
  SurfaceParams p = smooth(0.02);
  p.roughness = 0.03;
  const RoadSurface surf(planeField({0.0, 0.0}), p, 9);
  const Road r = straightRoad();
  double lo = 0, hi = 0;
  for (double s = 0; s < 300; s += 0.37)
    for (double l : {-4.0, -1.0, 2.0}) {
      const double d = surf.roadHeight(r, s, l) - surf.carriageHeight(r, s, l);
      lo = std::min(lo, d);
      hi = std::max(hi, d);
      EXPECT_NEAR(d, surf.roughness(r.path.at(s).offset(l)), 1e-12);  // a function of the point
    }
  EXPECT_GE(lo, -0.03);
  EXPECT_LE(hi, 0.03);
  EXPECT_GT(hi - lo, 0.01);  // centimetres of relief
}

TEST(SynthRoadSurface, CamberFadesToZeroInsideCrossings) {
  const RoadSurface surf(planeField({0.0, 0.0}), smooth(0.02), 1);
  Road r = straightRoad();
  r.crossings = {{100.0, 120.0}};
  const double ramp = surf.params().camber_ramp;
  EXPECT_DOUBLE_EQ(surf.camberWeight(r, 110), 0.0);
  EXPECT_DOUBLE_EQ(surf.camberWeight(r, 100), 0.0);
  EXPECT_NEAR(surf.camberWeight(r, 120 + 0.5 * ramp), 0.5, 1e-12);  // smoothstep(1/2)
  EXPECT_DOUBLE_EQ(surf.camberWeight(r, 120 + ramp), 1.0);
  EXPECT_DOUBLE_EQ(surf.camberWeight(r, 300), 1.0);
  // Inside the crossing the carriageway is flat across: both crossing roads are at h there.
  EXPECT_DOUBLE_EQ(surf.carriageHeight(r, 110, 4.0), surf.carriageHeight(r, 110, 0.0));
  // A loop's crossing near its start also fades the camber just before its end.
  RoadPath loop({0.0, 0.0}, 0.0);
  loop.arc(100, 2 * M_PI).close();
  Road ring(loop);
  ring.crossings = {{0.0, 5.0}};
  EXPECT_NEAR(surf.camberWeight(ring, loop.length() - 0.5 * ramp), 0.5, 1e-9);
}

TEST(SynthRoadSurface, AVehicleOnASlopeHasTheRoadsPitchAndRoll) {
  const double grade = 0.04, camber = 0.02;
  const RoadSurface surf(planeField({grade, 0.0}), smooth(camber), 1);  // uphill along +x
  const Road r = straightRoad();
  const double lane = -1.75;  // right-hand lane of the forward direction: falls to the right
  const SE3 up = surf.vehiclePose(r, 100, lane, true);
  const Eigen::Matrix3d R = up.rotation();
  // The surface there is z = grade x + camber y (y < 0): x along (1, 0, grade), z its normal.
  const Eigen::Vector3d x_up = Eigen::Vector3d(1, 0, grade).normalized(), n_up = Eigen::Vector3d(-grade, -camber, 1).normalized();
  EXPECT_LT((R.col(0) - x_up).norm(), 1e-9);
  EXPECT_LT((R.col(2) - n_up).norm(), 1e-9);
  EXPECT_GT(R.col(1).z(), 0.019);  // left (crown) side up by the cross-fall
  EXPECT_NEAR(up.translation().z(), grade * 100 - camber * 1.75, 1e-9);
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  // Driving the other way in the other lane (z = grade x - camber y): nose down, and again its
  // left side (towards the crown) higher.
  const Eigen::Matrix3d D = surf.vehiclePose(r, 100, -lane, false).rotation();
  EXPECT_LT((D.col(0) - Eigen::Vector3d(-1, 0, -grade).normalized()).norm(), 1e-9);
  EXPECT_LT((D.col(2) - Eigen::Vector3d(-grade, camber, 1).normalized()).norm(), 1e-9);
  EXPECT_GT(D.col(1).z(), 0.019);
}

/// Height of the first surface below (x, y, z_top).
double surfaceBelow(const SceneRenderer& r, double x, double y, double z_top) {
  return z_top - r.castRay({x, y, z_top}, {0, 0, -1}, 100.0);
}

TEST(SynthRoadSurface, CarsAndTheEgoStandOnTheRoadMesh) {
  for (const char* name : {"urban", "highway"}) {
    ScenarioConfig c;
    c.scenario = parseScenario(name);
    c.frames = 21;
    c.seed = 4;
    c.road_roughness = 0.0;  // the wheels then touch the mesh exactly where the pose says
    c.building_density = 0.0;  // (faster: only the ground matters here)
    c.clutter_density = 0.0;
    const Scene scene = generateScene(c);
    Scene statics = scene;  // the road without the cars standing on it
    statics.objects.erase(std::remove_if(statics.objects.begin(), statics.objects.end(),
                                         [](const SceneObject& o) { return o.moving; }),
                          statics.objects.end());
    SceneRenderer r(statics);
    double max_dz = 0, max_pitch = 0;
    size_t checked = 0;
    for (size_t f = 0; f < scene.frames; f += 10) {
      const double t = scene.frameTime(f);
      std::vector<SE3> vehicles = {scene.ego.at(t)};
      for (const SceneObject& o : scene.objects)
        if (o.moving) vehicles.push_back(o.poseAt(t));
      for (const SE3& v : vehicles) {
        const Eigen::Vector3d x = v.rotation().col(0), y = v.rotation().col(1), p = v.translation();
        // Four wheel contact points of the pose's plane vs the road mesh under them.
        for (double a : {-1.35, 1.35})
          for (double b : {-0.78, 0.78}) {
            const Eigen::Vector3d w = p + a * x + b * y;
            const double z = surfaceBelow(r, w.x(), w.y(), w.z() + 0.5);
            if (!std::isfinite(z)) continue;
            max_dz = std::max(max_dz, std::abs(z - w.z()));
            ++checked;
          }
        max_pitch = std::max(max_pitch, std::abs(std::asin(x.z())));
      }
    }
    EXPECT_GT(checked, 40u) << name;
    EXPECT_LT(max_dz, 0.03) << name;      // the crown between the wheels, kerb-free lanes
    EXPECT_LT(max_pitch, 0.05) << name;   // a few percent at most
  }
}

TEST(SynthRoadSurface, GroundTruthPosesClimbAndTilt) {
  ScenarioConfig c;
  c.frames = 200;
  c.seed = 7;
  const Scene scene = generateScene(c);
  double z_lo = 1e9, z_hi = -1e9, pitch_lo = 1e9, pitch_hi = -1e9, roll_max = 0;
  for (size_t f = 0; f < scene.frames; ++f) {
    const SE3 v = scene.ego.at(scene.frameTime(f));
    z_lo = std::min(z_lo, v.translation().z());
    z_hi = std::max(z_hi, v.translation().z());
    const double pitch = std::asin(v.rotation()(2, 0));
    pitch_lo = std::min(pitch_lo, pitch);
    pitch_hi = std::max(pitch_hi, pitch);
    roll_max = std::max(roll_max, std::abs(v.rotation().col(1).z()));
  }
  EXPECT_GT(z_hi - z_lo, 0.3);              // 200 frames of ~10 m/s over hills of a few percent
  EXPECT_GT(pitch_hi - pitch_lo, 0.005);
  EXPECT_GT(roll_max, 0.01);                // the lane's cross-fall (2 %)
  EXPECT_LT(roll_max, 0.06);
  // The flat world of earlier releases is still one setting away.
  c.max_grade = 0.0;
  c.camber = 0.0;
  const Scene flat = generateScene(c);
  for (size_t f = 0; f < flat.frames; f += 20) {
    const SE3 v = flat.ego.at(flat.frameTime(f));
    EXPECT_NEAR(v.translation().z(), 0.0, 1e-9);
    EXPECT_NEAR(v.rotation()(2, 2), 1.0, 1e-12);
  }
}

}  // namespace
