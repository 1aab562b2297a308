// Synthetic sensors against closed-form answers: a LiDAR over a ground plane and in front of
// a wall (ranges 1.73 / sin(-elevation) and 19.5 / (cos(e) cos(az))), its noise statistics,
// ring order, reflectance model and no sky returns; camera depth of a fronto-parallel wall.
#include <gtest/gtest.h>
#include <riw/datasets/synth/renderer.hpp>
#include <riw/datasets/synth/scene.hpp>

#include <cmath>

namespace {

using namespace riw;
using namespace riw::synth;

constexpr double kWallX = 19.5;  // front face of the wall box
constexpr double kVeloHeight = 1.73;

Mesh quadMesh(float half, float z) {
  Mesh m;
  m.vertices = {{-half, -half, z}, {half, -half, z}, {half, half, z}, {-half, half, z}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  m.triangle_material = {0, 0};
  return m;
}

Mesh boxMesh(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  Mesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z());
  const int f[6][4] = {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 3, 7, 5}};
  for (const auto& q : f) {
    m.triangles.emplace_back(q[0], q[1], q[2]);
    m.triangles.emplace_back(q[0], q[2], q[3]);
    m.triangle_material.insert(m.triangle_material.end(), {0, 0});
  }
  return m;
}

/// Ground plane z = 0 (class road) and a 1 m thick wall at x in [19.5, 20.5], |y| <= 10,
/// z in [0, 4] (class building); the ego stands still at the origin.
Scene analyticScene() {
  Scene s;
  s.scenario = "analytic";
  s.frames = 2;
  s.calib = kittiSequence00Calibration();
  s.T_vehicle_velo = SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, kVeloHeight));
  Material m;
  m.name = "grey";
  m.lidar_reflectivity = 0.5f;
  s.materials = {m};
  s.meshes = {quadMesh(500.0f, 0.0f), boxMesh({float(kWallX), -10.0f, 0.0f}, {float(kWallX) + 1.0f, 10.0f, 4.0f})};
  SceneObject ground;
  ground.mesh = 0;
  ground.semantic_class = cls::kRoad;
  SceneObject wall;
  wall.mesh = 1;
  wall.semantic_class = cls::kBuilding;
  s.objects = {ground, wall};
  s.ego.times = {0.0, 1.0};
  s.ego.poses = {SE3(), SE3()};
  return s;
}

TEST(SynthLidar, Hdl64LayoutHasTwoBlocks) {
  const std::vector<double> e = hdl64Elevations();
  ASSERT_EQ(e.size(), 64u);
  EXPECT_NEAR(e.front(), 2.0, 1e-9);
  EXPECT_NEAR(e[31], 2.0 - 31.0 / 3.0, 1e-9);
  EXPECT_NEAR(e[32], -8.83, 1e-9);
  EXPECT_NEAR(e.back(), -24.9, 1e-9);
  for (size_t i = 1; i < 32; ++i) EXPECT_NEAR(e[i - 1] - e[i], 1.0 / 3.0, 1e-9);
  for (size_t i = 33; i < 64; ++i) EXPECT_NEAR(e[i - 1] - e[i], (24.9 - 8.83) / 31.0, 1e-9);
}

TEST(SynthLidar, RangesMatchThePlaneAndTheWall) {
  const Scene scene = analyticScene();
  SceneRenderer r(scene);
  LidarConfig cfg = LidarConfig::ideal();  // the closed forms: no per-beam offsets or dropouts
  cfg.noise_seed = 5;
  const LidarScan scan = r.scanLidar(0, cfg);
  const std::vector<double> elev = hdl64Elevations();
  ASSERT_GT(scan.cloud.size(), 60000u);
  size_t ground = 0, wall = 0;
  double sum = 0, sum2 = 0;
  for (size_t i = 0; i < scan.cloud.size(); ++i) {
    const double e = elev[scan.ring[i]] * M_PI / 180.0;
    const double az = M_PI - 2.0 * M_PI * (scan.column[i] + 0.5) / cfg.azimuth_steps;
    const uint16_t c = labelClass(scan.cloud.label[i]);
    double expected;
    if (c == cls::kRoad) {
      ASSERT_LT(e, 0.0);
      expected = kVeloHeight / std::sin(-e);
      ++ground;
      // Reflectance model: rho * (0.2 + 0.8 cos(incidence)), incidence cos = sin(-e).
      EXPECT_NEAR(scan.cloud.intensity[i], 0.5 * (0.2 + 0.8 * std::sin(-e)), 1e-4);
    } else {
      ASSERT_EQ(c, cls::kBuilding);
      expected = kWallX / (std::cos(e) * std::cos(az));
      ++wall;
      // Measured points lie on the wall face within the range noise.
      EXPECT_NEAR(scan.cloud.xyz[i].x(), kWallX, 0.12);
    }
    EXPECT_NEAR(scan.true_range[i], expected, 2e-5 * expected + 1e-4) << "ring " << scan.ring[i];
    const double n = scan.range[i] - scan.true_range[i];
    sum += n;
    sum2 += n * n;
    EXPECT_NEAR(scan.cloud.xyz[i].cast<double>().norm(), scan.range[i], 1e-3);
  }
  EXPECT_GT(ground, 50000u);
  EXPECT_GT(wall, 3000u);
  const double mean = sum / scan.cloud.size(), sd = std::sqrt(sum2 / scan.cloud.size() - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.001);
  EXPECT_NEAR(sd, cfg.range_noise_sigma, 0.001);
}

TEST(SynthLidar, NoSkyReturnsAndRingOrder) {
  const Scene scene = analyticScene();
  SceneRenderer r(scene);
  const LidarScan scan = r.scanLidar(0);
  const std::vector<double> elev = hdl64Elevations();
  // Beams that point above the horizon return only where they hit the wall (|az| < atan(10/19.5)).
  for (size_t i = 0; i < scan.cloud.size(); ++i) {
    if (elev[scan.ring[i]] < 0) continue;
    EXPECT_EQ(labelClass(scan.cloud.label[i]), cls::kBuilding);
    EXPECT_LT(std::abs(std::atan2(scan.cloud.xyz[i].y(), scan.cloud.xyz[i].x())), std::atan(10.0 / kWallX) + 0.01);
  }
  // Beam-major ring order, columns increasing within a beam; starts behind the sensor.
  for (size_t i = 1; i < scan.cloud.size(); ++i) {
    ASSERT_LE(scan.ring[i - 1], scan.ring[i]);
    if (scan.ring[i - 1] == scan.ring[i]) {
      ASSERT_LT(scan.column[i - 1], scan.column[i]);
    }
  }
  const size_t last = scan.cloud.size() - 1;
  EXPECT_LT(scan.cloud.xyz[last].x(), 0.0f);  // lowest beam, last column: behind, right
  EXPECT_EQ(scan.ring[last], 63);
}

TEST(SynthLidar, NoiseIsSeeded) {
  const Scene scene = analyticScene();
  SceneRenderer r(scene);
  LidarConfig a, b;
  a.noise_seed = 1;
  b.noise_seed = 2;
  const LidarScan s1 = r.scanLidar(0, a), s2 = r.scanLidar(0, a), s3 = r.scanLidar(0, b);
  ASSERT_EQ(s1.cloud.size(), s2.cloud.size());
  EXPECT_EQ(s1.range, s2.range);
  EXPECT_NE(s1.range, s3.range);
}

TEST(SynthCamera, DepthOfAFrontoParallelWall) {
  const Scene scene = analyticScene();
  SceneRenderer r(scene);
  // Camera at (0, 0, 2) looking along world +x (camera z), camera x = world -y, y = world -z.
  Eigen::Matrix3d R;
  R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  const SE3 T_world_cam(R, Eigen::Vector3d(0, 0, 2));
  PinholeCamera cam;
  cam.fx = cam.fy = 100;
  cam.cx = 31.5;
  cam.cy = 23.5;
  cam.width = 64;
  cam.height = 48;
  CameraRenderOptions opt;
  const CameraFrame f = r.renderCameraAt(T_world_cam, cam, Lighting(), opt, 3);
  ASSERT_EQ(f.depth.cols, 64);
  // The wall spans |y| <= 10 and z in [0, 4]: at 19.5 m that is every pixel with
  // |v - cy| < 2/19.5*100 = 10.3 rows.
  int wall_pixels = 0;
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 64; ++u) {
      if (std::abs(v - cam.cy) > 10.0) continue;
      ASSERT_EQ(f.semantic.at<uint16_t>(v, u), cls::kBuilding) << u << "," << v;
      EXPECT_NEAR(f.depth.at<float>(v, u), kWallX, 1e-3);
      const double ray = std::sqrt(1.0 + std::pow((u - cam.cx) / cam.fx, 2) + std::pow((v - cam.cy) / cam.fy, 2));
      EXPECT_NEAR(f.range.at<float>(v, u), kWallX * ray, 2e-3);
      ++wall_pixels;
    }
  EXPECT_GT(wall_pixels, 1000);
  // Above the wall is sky: infinite range, class 0, no material.
  EXPECT_TRUE(std::isinf(f.range.at<float>(0, 32)));
  EXPECT_EQ(f.semantic.at<uint16_t>(0, 32), 0);
  EXPECT_EQ(f.material.at<uint16_t>(0, 32), CameraFrame::kNoMaterial);
  // Below the wall is the ground: depth 2 / tan(angle below the axis).
  const int v = 47;
  EXPECT_EQ(f.semantic.at<uint16_t>(v, 32), cls::kRoad);
  EXPECT_NEAR(f.depth.at<float>(v, 32), 2.0 * cam.fy / (v - cam.cy), 1e-3);
  // Normals: the wall faces -x (towards the camera), the ground +z.
  EXPECT_NEAR(f.normal.at<cv::Vec3f>(24, 32)[0], -1.0f, 1e-5);
  EXPECT_NEAR(f.normal.at<cv::Vec3f>(v, 32)[2], 1.0f, 1e-5);
  EXPECT_EQ(f.bgr.type(), CV_8UC3);
}

TEST(SynthCamera, ShadowsFollowTheSun) {
  const Scene scene = analyticScene();
  SceneRenderer r(scene);
  Eigen::Matrix3d R;  // looking straight down from 30 m above the wall's shadow side
  R << 0, -1, 0, -1, 0, 0, 0, 0, -1;
  const SE3 T_world_cam(R, Eigen::Vector3d(15, 0, 30));
  PinholeCamera cam;
  cam.fx = cam.fy = 40;
  cam.cx = 31.5;
  cam.cy = 31.5;
  cam.width = cam.height = 64;
  CameraRenderOptions opt;
  // Sun low in the east (+x, 20 deg): the 4 m wall at x = 19.5 shades the ground west of it
  // up to 4 / tan(20 deg) = 11 m, i.e. x in [8.5, 19.5].
  Lighting light = Lighting::fromSun(20.0, 0.0);
  const CameraFrame f = r.renderCameraAt(T_world_cam, cam, light, opt, 1);
  auto groundPixel = [&](double x) {
    // ground point (x, 0, 0) in the camera: camera x = -world y, y = -world x' offset
    const Eigen::Vector3d pc = T_world_cam.inverse() * Eigen::Vector3d(x, 0, 0);
    return cv::Point(static_cast<int>(std::lround(cam.fx * pc.x() / pc.z() + cam.cx)),
                     static_cast<int>(std::lround(cam.fy * pc.y() / pc.z() + cam.cy)));
  };
  EXPECT_EQ(f.sun_visible.at<uint8_t>(groundPixel(12.0)), 0);   // in the shadow
  EXPECT_EQ(f.sun_visible.at<uint8_t>(groundPixel(5.0)), 255);  // beyond it
  light.shadows = false;
  const CameraFrame g = r.renderCameraAt(T_world_cam, cam, light, opt, 1);
  EXPECT_EQ(g.sun_visible.at<uint8_t>(groundPixel(12.0)), 255);
}

TEST(SynthCamera, SensorImageIsGammaMappedAndSeeded) {
  cv::Mat lin(4, 4, CV_32FC3, cv::Scalar(0.25, 0.5, 1.0));
  SensorNoise quiet;
  quiet.gaussian_sigma = 0;
  quiet.shot_noise = 0;
  const cv::Mat a = toSensorImage(lin, quiet, 1);
  const cv::Vec3b p = a.at<cv::Vec3b>(0, 0);  // BGR
  EXPECT_EQ(p[2], static_cast<int>(std::lround(255 * std::pow(0.25, 1 / 2.2))));
  EXPECT_EQ(p[1], static_cast<int>(std::lround(255 * std::pow(0.5, 1 / 2.2))));
  EXPECT_EQ(p[0], 255);
  const SensorNoise noisy;
  EXPECT_EQ(cv::norm(toSensorImage(lin, noisy, 7), toSensorImage(lin, noisy, 7), cv::NORM_L1), 0.0);
  EXPECT_GT(cv::norm(toSensorImage(lin, noisy, 7), toSensorImage(lin, noisy, 8), cv::NORM_L1), 0.0);
}

}  // namespace
