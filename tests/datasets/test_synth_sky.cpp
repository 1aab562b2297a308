// Sky and daylight against known answers: Kasten-Young air mass, Rayleigh transmittance,
// Perez / Preetham terms, the sky gradient (zenith darker than the horizon, brighter towards
// the sun), cloud cover, the cosine-weighted sky irradiance, and the per-scene daylight
// (deterministic, in range, ambient and exposure consistent with the sun, used by the render).
#include <gtest/gtest.h>
#include <riw/datasets/synth/generator.hpp>
#include <riw/datasets/synth/renderer.hpp>
#include <riw/datasets/synth/sky.hpp>

#include <cmath>

namespace {

using namespace riw;
using namespace riw::synth;

float lum(const Eigen::Vector3f& c) { return 0.2126f * c.x() + 0.7152f * c.y() + 0.0722f * c.z(); }

Eigen::Vector3f direction(double elevation_deg, double azimuth_deg) {
  const double e = elevation_deg * M_PI / 180, a = azimuth_deg * M_PI / 180;
  return Eigen::Vector3d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)).cast<float>();
}

TEST(SynthSky, AirMassAndTransmittanceMatchTables) {
  EXPECT_NEAR(relativeAirMass(90.0), 1.0, 1e-3);
  EXPECT_NEAR(relativeAirMass(30.0), 1.9943, 1e-3);   // Kasten & Young 1989
  EXPECT_NEAR(relativeAirMass(0.0), 37.92, 0.05);
  // Pure Rayleigh (T = 1) at the zenith: optical depth 0.0973 at 550 nm -> 0.907.
  EXPECT_NEAR(atmosphericTransmittance(90.0, 1.0).y(), std::exp(-0.0973), 2e-3);
  // A lower sun and more haze: dimmer and redder.
  const Eigen::Vector3f high = atmosphericTransmittance(60.0, 3.0), low = atmosphericTransmittance(20.0, 3.0);
  EXPECT_LT(low.y(), high.y());
  EXPECT_LT(low.z() / low.x(), high.z() / high.x());
  EXPECT_LT(atmosphericTransmittance(60.0, 5.0).y(), high.y());
}

TEST(SynthSky, PerezTermsHaveTheirClosedForms) {
  EXPECT_FLOAT_EQ(skyGradation(1.0f, 3.0f), 1.0f);  // zenith
  EXPECT_FLOAT_EQ(skyGradation(0.0f, 3.0f), 0.0f);  // horizon
  EXPECT_NEAR(skyGradation(0.5f, 3.0f), std::exp(-0.3554 * 3 + 0.4275), 1e-6);  // 30 deg: exp(B)
  EXPECT_NEAR(circumsolar(1.0f, 3.0f), (5.3251 - 0.0681) + (0.3703 - 0.2010), 1e-5);  // C + E
  // Preetham's zenith luminance by hand: chi = (4/9 - 3/120)(pi - 2 * 40 deg) = 0.73207,
  // (4.0453 * 3 - 4.9710) tan(chi) - 0.2155 * 3 + 2.4192 = 8.2112 kcd/m^2.
  EXPECT_NEAR(zenithLuminance(50.0, 3.0), 8.2112, 0.002);
}

TEST(SynthSky, HorizonIsBrighterThanTheZenithAndTheSkyGlowsRoundTheSun) {
  DaylightParams p;
  p.elevation_deg = 30;
  p.azimuth_deg = 0;
  const Lighting l = Lighting::fromDaylight(makeDaylight(p));
  EXPECT_LT(lum(skyRadiance(l, direction(90, 0))), lum(skyRadiance(l, direction(2, 180))));
  // The zenith is bluer than the horizon.
  const Eigen::Vector3f z = skyRadiance(l, direction(90, 0)), h = skyRadiance(l, direction(2, 180));
  EXPECT_GT(z.z() / z.x(), h.z() / h.x());
  // At 10 deg elevation the sky gets brighter the closer the view turns to the sun (from 135
  // deg on: Perez's E cos^2 term brightens the anti-solar side a little).
  float prev = 0;
  for (double az : {135.0, 90.0, 45.0, 15.0, 0.0}) {
    const float L = lum(skyRadiance(l, direction(10, az)));
    EXPECT_GT(L, prev) << az;
    prev = L;
  }
  EXPECT_GT(lum(skyRadiance(l, direction(30, 0))), 3.0f * lum(skyRadiance(l, direction(30, 180))));  // the disc
}

TEST(SynthSky, CloudsCoverTheirShareOfTheLayer) {
  Lighting l;
  EXPECT_EQ(cloudDensity(l, direction(60, 10)), 0.0f);  // no clouds by default
  l.cloud_cover = 0.4f;
  size_t covered = 0, total = 0;
  for (uint64_t seed = 1; seed <= 256; ++seed) {  // many independent patches of the layer
    l.cloud_seed = seed * 0x9E3779B97F4A7C15ull;
    for (int i = 0; i < 5; ++i)
      for (int j = 0; j < 10; ++j) {
        covered += cloudDensity(l, direction(40 + 10 * i, 36 * j)) > 0.0f ? 1 : 0;
        ++total;
      }
  }
  EXPECT_NEAR(static_cast<double>(covered) / static_cast<double>(total), 0.4, 0.06);
  l.cloud_cover = 0.0f;
  EXPECT_EQ(cloudDensity(l, direction(60, 10)), 0.0f);
  // A cloudy sky is greyer: clouds are white-grey, the clear zenith deep blue.
  DaylightParams p;
  p.cloud_cover = 0.6;
  p.cloud_seed = 5;
  const Lighting cloudy = Lighting::fromDaylight(makeDaylight(p));
  p.cloud_cover = 0.0;
  const Lighting clear = Lighting::fromDaylight(makeDaylight(p));
  double blue_clear = 0, blue_cloudy = 0;
  int clouded = 0;
  for (double e : {8.0, 12.0, 16.0, 25.0})
    for (int j = 0; j < 72; ++j) {
      const Eigen::Vector3f d = direction(e, 5.0 * j + 200);
      if (cloudDensity(cloudy, d) < 0.5f) continue;
      const Eigen::Vector3f a = skyRadiance(clear, d), b = skyRadiance(cloudy, d);
      blue_clear += a.z() / a.x();
      blue_cloudy += b.z() / b.x();
      ++clouded;
    }
  EXPECT_GT(clouded, 30);
  EXPECT_LT(blue_cloudy, 0.85 * blue_clear);
}

TEST(SynthSky, IrradianceOfAUniformSkyIsItsRadiance) {
  Lighting l;
  l.sun_color = Eigen::Vector3f::Zero();
  l.sky_zenith = l.sky_horizon = Eigen::Vector3f(0.2f, 0.4f, 0.7f);
  EXPECT_LT((skyIrradiance(l) - l.sky_zenith).norm(), 1e-5);
  // Brighter horizon: the cosine-weighted mean of the Perez weight is ~0.69 at T = 3, so the
  // irradiance lies between the two colours, nearer the zenith's.
  l.sky_horizon = Eigen::Vector3f(0.8f, 0.8f, 0.8f);
  const Eigen::Vector3f e = skyIrradiance(l);
  EXPECT_GT(e.x(), 0.2f);
  EXPECT_LT(e.x(), 0.5f);
}

TEST(SynthSky, DaylightIsConsistentWithItsSun) {
  const SkyConfig cfg;
  const SunDefaults ref = makeDaylight(DaylightParams{}, cfg);
  EXPECT_LT((ref.sun_color - Lighting{}.sun_color).norm(), 1e-5);  // the reference sun
  EXPECT_NEAR(ref.exposure, 1.0, 1e-5);
  DaylightParams lowp;
  lowp.elevation_deg = 25;
  lowp.turbidity = 4;
  const SunDefaults low = makeDaylight(lowp, cfg);
  EXPECT_LT(low.sun_color.y(), ref.sun_color.y());                                   // dimmer
  EXPECT_LT(low.sun_color.z() / low.sun_color.x(), ref.sun_color.z() / ref.sun_color.x());  // warmer
  EXPECT_LT(lum(low.sky_zenith), lum(ref.sky_zenith));                               // darker sky
  // Under an open sky (view factor 1) the reference daylight's diffuse share is the configured one.
  const float sin_r = static_cast<float>(std::sin(50 * M_PI / 180));
  SkyConfig open = cfg;
  open.sky_view_factor = 1.0;
  const SunDefaults ref_open = makeDaylight(DaylightParams{}, open);
  EXPECT_NEAR(lum(ref_open.ambient) / lum(ref_open.ambient + ref_open.sun_color * sin_r), cfg.diffuse_fraction, 1e-5);
  // In a street: open sky through the sky view factor plus light bounced off the surroundings.
  const Eigen::Vector3f D = skyIrradianceScale(cfg) * skyIrradiance(Lighting::fromDaylight(low));
  const float sin_e = static_cast<float>(std::sin(25 * M_PI / 180));
  const Eigen::Vector3f expected =
      float(cfg.sky_view_factor) * D + float((1 - cfg.sky_view_factor) * cfg.surround_albedo) * (low.sun_color * sin_e + D);
  EXPECT_LT((low.ambient - expected).norm(), 1e-5);
  EXPECT_GT(skyIrradianceScale(cfg), 0.1f);  // the rendered sky is a few times too bright as light
  EXPECT_LT(skyIrradianceScale(cfg), 1.0f);
  // Auto exposure restores the reference brightness of a grey horizontal surface.
  EXPECT_GT(low.exposure, 1.0);
  EXPECT_NEAR(low.exposure * lum(low.sun_color * sin_e + low.ambient), lum(ref.sun_color * sin_r + ref.ambient), 1e-4);
}

TEST(SynthSky, ScenesDrawTheirDaylightFromTheSeed) {
  SkyConfig cfg;
  int cloudy = 0;
  for (uint64_t seed = 1; seed <= 40; ++seed) {
    const SunDefaults s = sampleDaylight(cfg, seed);
    EXPECT_GE(s.elevation_deg, cfg.elevation_min_deg);
    EXPECT_LE(s.elevation_deg, cfg.elevation_max_deg);
    EXPECT_GE(s.turbidity, cfg.turbidity_min);
    EXPECT_LE(s.turbidity, cfg.turbidity_max);
    cloudy += s.cloud_cover > 0 ? 1 : 0;
    EXPECT_EQ(sampleDaylight(cfg, seed).sun_color, s.sun_color);
  }
  EXPECT_GT(cloudy, 8);
  EXPECT_LT(cloudy, 32);
  EXPECT_NE(sampleDaylight(cfg, 1).elevation_deg, sampleDaylight(cfg, 2).elevation_deg);
  // The generator stores the draw; the render's sun (and so its shadow rays) comes from it.
  ScenarioConfig sc;
  sc.frames = 2;
  sc.seed = 9;
  const Scene scene = generateScene(sc);
  EXPECT_EQ(scene.sun.elevation_deg, sampleDaylight(sc.sky, 9).elevation_deg);
  const Lighting l = Lighting::fromDaylight(scene.sun);
  EXPECT_LT((l.sun_direction - direction(scene.sun.elevation_deg, scene.sun.azimuth_deg)).norm(), 1e-6);
  EXPECT_EQ(l.ambient, scene.sun.ambient);
  // Without randomisation: the renderer's historical colours.
  cfg.randomize = false;
  const SunDefaults fixed = sampleDaylight(cfg, 3);
  EXPECT_EQ(fixed.sun_color, Lighting{}.sun_color);
  EXPECT_EQ(fixed.ambient, Lighting{}.ambient);
  EXPECT_EQ(fixed.cloud_cover, 0.0);
  EXPECT_GE(fixed.elevation_deg, 35.0);
  EXPECT_LE(fixed.elevation_deg, 60.0);
}

TEST(SynthSky, RenderShowsTheSkyModelWhereRaysEscape) {
  // One ground quad, a camera looking over it at the horizon: the upper rows are sky.
  Scene s;
  s.frames = 1;
  s.calib = kittiSequence00Calibration();
  Material m;
  s.materials = {m};
  Mesh q;
  q.vertices = {{-50, -50, 0}, {50, -50, 0}, {50, 50, 0}, {-50, 50, 0}};
  q.triangles = {{0, 1, 2}, {0, 2, 3}};
  q.triangle_material = {0, 0};
  s.meshes = {q};
  SceneObject ground;
  s.objects = {ground};
  s.ego.times = {0.0};
  s.ego.poses = {SE3()};
  SceneRenderer r(s);
  PinholeCamera cam;
  cam.fx = cam.fy = 30;
  cam.cx = 15.5;
  cam.cy = 15.5;
  cam.width = cam.height = 32;
  // Camera frame: x right, y down, z forward; world: looking along +x from 1.6 m.
  Eigen::Matrix3d R;
  R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  const SE3 T_world_cam(Eigen::Quaterniond(R), Eigen::Vector3d(0, 0, 1.6));
  DaylightParams p;
  p.cloud_cover = 0.5;
  p.cloud_seed = 3;
  const Lighting light = Lighting::fromDaylight(makeDaylight(p));
  const CameraFrame f = r.renderCameraAt(T_world_cam, cam, light, CameraRenderOptions{}, 1);
  for (int v : {0, 5, 10})
    for (int u : {0, 16, 31}) {
      ASSERT_TRUE(std::isinf(f.range.at<float>(v, u)));
      const Eigen::Vector3f d = (R * Eigen::Vector3d((u - 15.5) / 30, (v - 15.5) / 30, 1).normalized()).cast<float>();
      const Eigen::Vector3f expected = skyRadiance(light, d) * light.exposure;
      const cv::Vec3f got = f.linear_rgb.at<cv::Vec3f>(v, u);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], expected[c], 1e-5) << v << " " << u;
    }
}

}  // namespace
