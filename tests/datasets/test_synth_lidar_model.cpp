// The synthetic LiDAR's sensor model against closed forms on a ground plane seen from 1.73 m
// (ring b meets it at range h / sin(-e_b) with incidence cosine sin(-e_b)): random dropouts at
// their configured rate, detection probability and specular loss per ring, remission =
// rho (f + (1 - f) cos) exp(-r / decay), per-beam calibration (elevation, range bias), range
// noise growing with range, returns from inside a penetrable layer, and a marking brighter than
// the asphalt around it in the default (realistic) configuration.
#include <gtest/gtest.h>
#include <riw/datasets/synth/renderer.hpp>
#include <riw/datasets/synth/scene.hpp>

#include <cmath>
#include <map>

namespace {

using namespace riw;
using namespace riw::synth;

constexpr double kH = 1.73;

Mesh rectMesh(float x0, float y0, float x1, float y1, float z, uint16_t material) {
  Mesh m;
  m.vertices = {{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  m.triangle_material = {material, material};
  return m;
}

/// A 1 km ground plane of one material (index 0), optionally a second strip (material 1).
Scene groundScene(const Material& ground, const Material* strip = nullptr) {
  Scene s;
  s.frames = 1;
  s.calib = kittiSequence00Calibration();
  s.T_vehicle_velo = SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, kH));
  s.materials = {ground};
  s.meshes = {rectMesh(-500, -500, 500, 500, 0.0f, 0)};
  SceneObject g;
  g.mesh = 0;
  g.semantic_class = cls::kRoad;
  s.objects = {g};
  if (strip) {
    s.materials.push_back(*strip);
    s.meshes.push_back(rectMesh(8.0f, -6.0f, 11.0f, 6.0f, 0.01f, 1));  // a 3 m wide painted band
    SceneObject m;
    m.mesh = 1;
    m.semantic_class = cls::kLaneMarking;
    s.objects.push_back(m);
  }
  s.ego.times = {0.0, 1.0};
  s.ego.poses = {SE3(), SE3()};
  return s;
}

Material material(float rho, float specular = 0.0f, float penetration = 0.0f) {
  Material m;
  m.lidar_reflectivity = rho;
  m.specular = specular;
  m.lidar_penetration = penetration;
  return m;
}

/// Points per ring.
std::map<int, size_t> ringCounts(const LidarScan& s) {
  std::map<int, size_t> n;
  for (uint16_t r : s.ring) ++n[r];
  return n;
}

TEST(SynthLidarModel, RandomDropoutsHappenAtTheirConfiguredRate) {
  const Scene scene = groundScene(material(0.5f));
  SceneRenderer r(scene);
  LidarConfig all = LidarConfig::ideal(), lossy = all;
  lossy.dropout_rate = 0.1;
  const size_t n_all = r.scanLidar(0, all).cloud.size(), n_lossy = r.scanLidar(0, lossy).cloud.size();
  ASSERT_GT(n_all, 100000u);
  // Binomial sd of the kept share: sqrt(0.09 / 1.1e5) = 0.0009.
  EXPECT_NEAR(static_cast<double>(n_lossy) / n_all, 0.9, 0.004);
  lossy.dropout_rate = 0.0;
  EXPECT_EQ(r.scanLidar(0, lossy).cloud.size(), n_all);
}

TEST(SynthLidarModel, DetectionAndSpecularLossFollowTheReturnStrengthPerRing) {
  const float rho = 0.3f, spec = 0.7f;
  const Scene scene = groundScene(material(rho, spec));
  SceneRenderer r(scene);
  LidarConfig cfg = LidarConfig::ideal();
  cfg.detection_threshold = 4.5e-4;
  cfg.detection_softness = 0.3;
  cfg.specular_loss = 1.0;
  const LidarScan scan = r.scanLidar(0, cfg);
  const std::map<int, size_t> n = ringCounts(scan);
  const std::vector<double> elev = hdl64Elevations();
  int rings_checked = 0, partial = 0;
  for (int b = 0; b < 64; ++b) {
    const double e = -elev[static_cast<size_t>(b)] * M_PI / 180.0;
    if (e <= 0.01) continue;
    const double range = kH / std::sin(e), cosi = std::sin(e);
    if (range > cfg.max_range) continue;
    const double p = lidarDetectionProbability(lidarReturnStrength(rho, cosi, 1.0, range), cfg) *
                     (1.0 - spec * spec * (1.0 - 0.5 * cosi));
    const double expected = p * cfg.azimuth_steps, sd = std::sqrt(cfg.azimuth_steps * p * (1 - p));
    const double got = n.count(b) ? static_cast<double>(n.at(b)) : 0.0;
    EXPECT_NEAR(got, expected, 4.0 * sd + 1.0) << "ring " << b << " range " << range;
    ++rings_checked;
    partial += (p > 0.05 && p < 0.95) ? 1 : 0;
  }
  EXPECT_GT(rings_checked, 40);
  EXPECT_GT(partial, 5);  // the detection edge falls inside the ground's range span
  // The far (grazing, weak) rings lose most returns, the near ones few.
  EXPECT_LT(n.count(10) ? n.at(10) : 0u, n.at(60) / 4);  // 74 m vs 4.4 m
}

TEST(SynthLidarModel, RemissionIsReflectivityIncidenceAndRangeFalloff) {
  const float rho = 0.4f;
  const Scene scene = groundScene(material(rho));
  SceneRenderer r(scene);
  LidarConfig cfg = LidarConfig::ideal();
  cfg.intensity_incidence_floor = 0.5;
  cfg.intensity_range_decay = 150.0;
  const LidarScan scan = r.scanLidar(0, cfg);
  ASSERT_GT(scan.cloud.size(), 100000u);
  for (size_t i = 0; i < scan.cloud.size(); i += 97) {
    const double cosi = scan.incidence_cos[i], range = scan.true_range[i];
    const double expected = rho * (0.5 + 0.5 * cosi) * std::exp(-range / 150.0);
    EXPECT_NEAR(scan.cloud.intensity[i], expected, 1e-5) << "range " << range;
  }
}

TEST(SynthLidarModel, MarkingsAreBrighterThanAsphaltAndRemissionsAreQuantised) {
  const Material asphalt = material(0.42f), paint = material(0.9f);
  const Scene scene = groundScene(asphalt, &paint);
  SceneRenderer r(scene);
  const LidarConfig cfg;  // the default, realistic sensor
  const LidarScan scan = r.scanLidar(0, cfg);
  double sum_paint = 0, sum_road = 0;
  size_t n_paint = 0, n_road = 0;
  for (size_t i = 0; i < scan.cloud.size(); ++i) {
    const float v = scan.cloud.intensity[i];
    ASSERT_GE(v, 0.0f);
    ASSERT_LE(v, 1.0f);
    ASSERT_NEAR(v * 100.0f, std::round(v * 100.0f), 1e-3f);  // multiples of 0.01
    const Eigen::Vector3f& p = scan.cloud.xyz[i];
    if (labelClass(scan.cloud.label[i]) == cls::kLaneMarking) {
      sum_paint += v;
      ++n_paint;
    } else if (p.x() > 7.0f && p.x() < 12.0f && std::abs(p.y()) < 8.0f && !(p.x() > 8.0f && p.x() < 11.0f && std::abs(p.y()) < 6.0f)) {
      sum_road += v;  // asphalt around the band, same range
      ++n_road;
    }
  }
  ASSERT_GT(n_paint, 300u);
  ASSERT_GT(n_road, 100u);
  EXPECT_GT(sum_paint / n_paint, 1.6 * sum_road / n_road);
}

TEST(SynthLidarModel, BeamCalibrationIsFixedPerSensorAndShapesTheRings) {
  LidarConfig cfg = LidarConfig::ideal();
  cfg.beam_elevation_sigma_deg = 0.1;
  cfg.beam_range_bias_sigma = 0.02;
  cfg.range_noise_sigma = 0.0;
  const LidarBeamCalibration a = lidarBeamCalibration(cfg), b = lidarBeamCalibration(cfg);
  EXPECT_EQ(a.elevation_deg, b.elevation_deg);
  cfg.calibration_seed += 1;
  EXPECT_NE(lidarBeamCalibration(cfg).elevation_deg, a.elevation_deg);
  cfg.calibration_seed -= 1;
  const std::vector<double> nominal = hdl64Elevations();
  double ss = 0;
  for (size_t k = 0; k < 64; ++k) ss += std::pow(a.elevation_deg[k] - nominal[k], 2);
  EXPECT_NEAR(std::sqrt(ss / 64), 0.1, 0.035);  // sd estimate from 64 beams: +-9 %
  // The rays follow the calibrated elevations, the measured range carries the beam's bias.
  const Scene scene = groundScene(material(0.5f));
  SceneRenderer r(scene);
  const LidarScan scan = r.scanLidar(0, cfg);
  ASSERT_GT(scan.cloud.size(), 100000u);
  for (size_t i = 0; i < scan.cloud.size(); i += 101) {
    const size_t ring = scan.ring[i];
    const double e = -a.elevation_deg[ring] * M_PI / 180.0;
    EXPECT_NEAR(scan.true_range[i], kH / std::sin(e), 2e-5 * scan.true_range[i] + 1e-4) << "ring " << ring;
    EXPECT_NEAR(scan.range[i] - scan.true_range[i], a.range_bias_m[ring], 1e-4);
  }
}

TEST(SynthLidarModel, RangeNoiseGrowsWithRange) {
  LidarConfig cfg = LidarConfig::ideal();
  cfg.range_noise_sigma = 0.01;
  cfg.range_noise_per_m = 0.001;
  const Scene scene = groundScene(material(0.5f));
  SceneRenderer r(scene);
  const LidarScan scan = r.scanLidar(0, cfg);
  // Rings 63 (4.1 m) and 24 (16.5 m): sigma 1.41 cm and 2.65 cm.
  for (int ring : {63, 24}) {
    double s = 0, s2 = 0, range = 0;
    size_t n = 0;
    for (size_t i = 0; i < scan.cloud.size(); ++i) {
      if (scan.ring[i] != ring) continue;
      const double d = scan.range[i] - scan.true_range[i];
      s += d;
      s2 += d * d;
      range += scan.true_range[i];
      ++n;
    }
    ASSERT_GT(n, 2000u);
    const double sd = std::sqrt(s2 / n - (s / n) * (s / n)), expected = 0.01 + 0.001 * range / n;
    EXPECT_NEAR(sd, expected, 0.06 * expected) << "ring " << ring;  // 2083 samples: +-1.6 % sd
  }
}

TEST(SynthLidarModel, VolumeReturnsComeFromInsideThePenetrableLayer) {
  const float depth = 0.05f;
  const Scene scene = groundScene(material(0.5f, 0.0f, depth));
  SceneRenderer r(scene);
  LidarConfig cfg = LidarConfig::ideal();
  cfg.range_noise_sigma = 0.0;
  LidarConfig hard = cfg;
  cfg.volume_returns = true;
  const LidarScan scan = r.scanLidar(0, cfg);
  double sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < scan.cloud.size(); ++i) {
    const double along = scan.range[i] - scan.true_range[i];
    ASSERT_GE(along, -1e-5);
    ASSERT_LE(along, 0.5 + 1e-4);  // the along-ray shift is capped
    const double below = along * scan.incidence_cos[i];  // depth under the surface
    ASSERT_LE(below, depth + 1e-4);
    if (scan.incidence_cos[i] > 0.11) {  // never capped there: depth uniform in [0, penetration]
      sum += below;
      ++n;
    }
  }
  ASSERT_GT(n, 50000u);
  EXPECT_NEAR(sum / n, 0.5 * depth, 0.03 * depth);
  // The ideal sensor (volume_returns off) sees the surface itself.
  const LidarScan flat = r.scanLidar(0, hard);
  for (size_t i = 0; i < flat.cloud.size(); i += 50) EXPECT_NEAR(flat.range[i], flat.true_range[i], 1e-4);
}

}  // namespace
