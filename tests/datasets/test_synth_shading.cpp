// Camera material shading against closed-form answers on a ground plane seen from 2 m: a
// diffuse material has exactly the Lambertian + hemispherical-ambient radiance (no highlight);
// a glossy one peaks at the pixel whose Blinn half vector is the plane normal, and the peak
// follows the sun; a clear coat adds Schlick-Fresnel times the sky above ~17 deg and less
// (the street band) towards the horizon; vertex normals are interpolated barycentrically.
#include <gtest/gtest.h>
#include <riw/core/error.hpp>
#include <riw/datasets/synth/renderer.hpp>
#include <riw/datasets/synth/scene.hpp>

#include <cmath>

namespace {

using namespace riw;
using namespace riw::synth;

constexpr double kPitch = 0.35;  // rad, camera pitched down
constexpr double kHeight = 2.0;  // m above the plane
constexpr float kAmbient = 0.2f;

Mesh triangleMesh(const std::vector<Eigen::Vector3f>& v) {
  Mesh m;
  m.vertices = v;
  for (size_t i = 2; i < v.size(); ++i) m.triangles.emplace_back(0, static_cast<int>(i) - 1, static_cast<int>(i));
  m.triangle_material.assign(m.triangles.size(), 0);
  return m;
}

Scene planeScene(const Material& material, const Mesh& mesh) {
  Scene s;
  s.scenario = "analytic";
  s.frames = 1;
  s.calib = kittiSequence00Calibration();
  s.materials = {material};
  s.meshes = {mesh};
  SceneObject o;
  o.mesh = 0;
  o.semantic_class = cls::kRoad;
  s.objects = {o};
  s.ego.times = {0.0, 1.0};
  s.ego.poses = {SE3(), SE3()};
  return s;
}
Scene planeScene(const Material& material) {
  return planeScene(material, triangleMesh({{-300, -300, 0}, {300, -300, 0}, {300, 300, 0}, {-300, 300, 0}}));
}

PinholeCamera testCamera() {
  PinholeCamera c;
  c.fx = c.fy = 60;
  c.cx = 32;
  c.cy = 24;
  c.width = 64;
  c.height = 48;
  return c;
}

/// Camera at kHeight looking along world +x, pitched down by kPitch (z forward, x right, y down).
Eigen::Matrix3d cameraRotation() {
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(0, -1, 0);
  R.col(2) = Eigen::Vector3d(std::cos(kPitch), 0, -std::sin(kPitch));
  R.col(1) = R.col(2).cross(R.col(0));
  return R;
}
SE3 cameraPose() { return SE3(cameraRotation(), Eigen::Vector3d(0, 0, kHeight)); }

/// World direction of the ray through pixel (u, v) (pixel centres at integer coordinates).
Eigen::Vector3d pixelRay(int u, int v) {
  const PinholeCamera c = testCamera();
  return (cameraRotation() * Eigen::Vector3d((u - c.cx) / c.fx, (v - c.cy) / c.fy, 1.0)).normalized();
}
/// The sun direction whose mirror reflection on the plane z = 0 reaches pixel (u, v).
Eigen::Vector3f mirrorSun(int u, int v) {
  const Eigen::Vector3d d = pixelRay(u, v);
  return Eigen::Vector3f(static_cast<float>(d.x()), static_cast<float>(d.y()), static_cast<float>(-d.z()));
}

Lighting testLight(const Eigen::Vector3f& sun) {
  Lighting l;
  l.sun_direction = sun.normalized();
  l.sun_color = {1, 1, 1};
  l.ambient = Eigen::Vector3f::Constant(kAmbient);
  l.sky_zenith = l.sky_horizon = Eigen::Vector3f::Zero();
  return l;
}

CameraFrame render(const Scene& s, const Lighting& l) {
  SceneRenderer r(s);
  CameraRenderOptions opt;
  return r.renderCameraAt(cameraPose(), testCamera(), l, opt, 0);
}

Material matte() {
  Material m;
  m.name = "matte";
  m.albedo = {0.5f, 0.4f, 0.3f};
  return m;
}

float red(const CameraFrame& f, int u, int v) { return f.linear_rgb.at<cv::Vec3f>(v, u)[0]; }
bool hits(const CameraFrame& f, int u, int v) { return std::isfinite(f.range.at<float>(v, u)); }

TEST(SynthShading, DiffuseMaterialHasExactlyLambertianRadianceAndNoHighlight) {
  const Eigen::Vector3f sun = mirrorSun(32, 24).normalized();
  const CameraFrame f = render(planeScene(matte()), testLight(sun));
  int checked = 0;
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 64; ++u) {
      if (!hits(f, u, v)) continue;
      ++checked;
      const cv::Vec3f c = f.linear_rgb.at<cv::Vec3f>(v, u);
      // albedo * (ambient * (0.55 + 0.45 n_z) + sun * n.l), n = +z
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(c[k], matte().albedo[k] * (kAmbient + sun.z()), 1e-5f) << u << "," << v;
    }
  EXPECT_GT(checked, 64 * 30);
}

TEST(SynthShading, HighlightSitsWhereTheHalfVectorIsTheNormalAndFollowsTheSun) {
  Material glossy = matte();
  glossy.specular = 0.6f;
  glossy.shininess = 1000.0f;  // sharp: the lobe, not the sky reflection, decides the peak pixel
  for (const auto& [pu, pv] : {std::pair<int, int>{32, 24}, std::pair<int, int>{44, 30}}) {
    const Lighting l = testLight(mirrorSun(pu, pv));
    const CameraFrame g = render(planeScene(glossy), l), d = render(planeScene(matte()), l);
    int best_u = -1, best_v = -1;
    float best = -1;
    for (int v = 0; v < 48; ++v)
      for (int u = 0; u < 64; ++u) {
        if (!hits(g, u, v)) continue;
        const float excess = red(g, u, v) - red(d, u, v);
        if (excess > best) best = excess, best_u = u, best_v = v;
        // Blinn-Phong: 0.6 (n.h)^1000 plus a Fresnel-weighted sky reflection (<= 0.35 * 0.6 * 1.5).
        const Eigen::Vector3d h = (l.sun_direction.cast<double>() - pixelRay(u, v)).normalized();
        const double lobe = 0.6 * std::pow(h.z(), 1000.0);
        EXPECT_GE(excess, lobe - 1e-4) << u << "," << v;
        EXPECT_LE(excess, lobe + 0.315) << u << "," << v;
        if (lobe < 1e-3 && std::abs(u - pu) + std::abs(v - pv) > 12) {
          EXPECT_LT(excess, 0.05f) << u << "," << v;
        }
      }
    EXPECT_EQ(best_u, pu);
    EXPECT_EQ(best_v, pv);
    EXPECT_GT(best, 0.6f);
  }
}

TEST(SynthShading, ClearCoatReflectsSchlickFresnelTimesTheSkyAndLessNearTheHorizon) {
  Material coat = matte();
  coat.clearcoat = 1.0f;
  Lighting l = testLight({0, 0, 1});
  l.sun_color = Eigen::Vector3f::Zero();  // sky light only
  l.sky_zenith = l.sky_horizon = Eigen::Vector3f(0.3f, 0.5f, 0.9f);
  const CameraFrame c = render(planeScene(coat), l), d = render(planeScene(matte()), l);
  int steep = 0, grazing = 0;
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 64; ++u) {
      if (!hits(c, u, v)) continue;
      const Eigen::Vector3d ray = pixelRay(u, v);
      const double cos_i = -ray.z();  // incidence on the plane; the mirror ray rises by asin(cos_i)
      const double fresnel = 0.04 + 0.96 * std::pow(1.0 - cos_i, 5.0);
      const cv::Vec3f ec = c.linear_rgb.at<cv::Vec3f>(v, u), ed = d.linear_rgb.at<cv::Vec3f>(v, u);
      if (cos_i >= 0.31) {  // reflects the sky
        ++steep;
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(ec[k] - ed[k], fresnel * l.sky_zenith[k], 1e-4) << u << "," << v;
      } else if (cos_i < 0.1) {  // reflects the darker street band
        ++grazing;
        EXPECT_LT(ec[2] - ed[2], fresnel * l.sky_zenith[2] - 1e-3) << u << "," << v;
        EXPECT_GT(ec[2] - ed[2], 0.0f) << u << "," << v;
      }
    }
  EXPECT_GT(steep, 500);
  EXPECT_GT(grazing, 50);
}

TEST(SynthShading, VertexNormalsAreInterpolatedBarycentrically) {
  Mesh tri = triangleMesh({{1, -20, 0}, {40, 0, 0}, {1, 20, 0}});
  const std::vector<Eigen::Vector3f> n = {Eigen::Vector3f(0.1f, 0, 1).normalized(), Eigen::Vector3f(0, 0, 1),
                                          Eigen::Vector3f(-0.1f, 0.1f, 1).normalized()};
  const CameraFrame flat = render(planeScene(matte(), tri), testLight({0.3f, 0.2f, 1.0f}));
  tri.normals = n;
  const CameraFrame smooth = render(planeScene(matte(), tri), testLight({0.3f, 0.2f, 1.0f}));
  int checked = 0;
  for (int v = 0; v < 48; v += 3)
    for (int u = 0; u < 64; u += 3) {
      if (!hits(smooth, u, v)) continue;
      const Eigen::Vector3d ray = pixelRay(u, v);
      const Eigen::Vector3d p = Eigen::Vector3d(0, 0, kHeight) + (-kHeight / ray.z()) * ray;
      // Barycentric weights of p in the (x, y) plane.
      const Eigen::Vector2d a(1, -20), b(40, 0), c(1, 20), q(p.x(), p.y());
      const double den = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
      const double wb = ((q - a).x() * (c - a).y() - (q - a).y() * (c - a).x()) / den;
      const double wc = ((b - a).x() * (q - a).y() - (b - a).y() * (q - a).x()) / den;
      if (wb < 0.02 || wc < 0.02 || wb + wc > 0.98) continue;  // stay off the edges
      const Eigen::Vector3f expected =
          ((1 - wb - wc) * n[0].cast<double>() + wb * n[1].cast<double>() + wc * n[2].cast<double>()).normalized().cast<float>();
      if (expected.cast<double>().dot(ray) > -0.05) continue;  // near-grazing: the renderer bends those
      const cv::Vec3f got = smooth.normal.at<cv::Vec3f>(v, u), face = flat.normal.at<cv::Vec3f>(v, u);
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(got[k], expected[k], 2e-3f) << u << "," << v;
        EXPECT_NEAR(face[k], k == 2 ? 1.0f : 0.0f, 1e-6f);
      }
      ++checked;
    }
  EXPECT_GT(checked, 20);
}

TEST(SynthShading, RejectsMeshesWhoseNormalsDoNotMatchTheVertices) {
  Mesh tri = triangleMesh({{1, -20, 0}, {40, 0, 0}, {1, 20, 0}});
  tri.normals = {Eigen::Vector3f::UnitZ(), Eigen::Vector3f::UnitZ()};
  const Scene s = planeScene(matte(), tri);
  EXPECT_THROW(SceneRenderer r(s), riw::Error);
}

}  // namespace
