#include <riw/core/error.hpp>
#include <riw/core/log.hpp>

#include <cmath>

#include "embree_scene.hpp"
#include "random.hpp"

namespace riw::synth {
namespace {

void embreeError(void*, RTCError code, const char* msg) { spdlog::error("embree error {}: {}", static_cast<int>(code), msg ? msg : ""); }

RTCGeometry triangleGeometry(RTCDevice device, const Mesh& mesh, const Eigen::Matrix3f& R, const Eigen::Vector3f& t) {
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                        mesh.vertices.size()));
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3f p = R * mesh.vertices[i] + t;
    v[3 * i] = p.x();
    v[3 * i + 1] = p.y();
    v[3 * i + 2] = p.z();
  }
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                             3 * sizeof(unsigned), mesh.triangles.size()));
  for (size_t i = 0; i < mesh.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) idx[3 * i + static_cast<size_t>(k)] = static_cast<unsigned>(mesh.triangles[i][k]);
  rtcCommitGeometry(g);
  return g;
}

void setInstanceTransform(RTCGeometry g, const Eigen::Matrix3f& R, const Eigen::Vector3f& t) {
  float xfm[12];  // column-major 3x4
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) xfm[c * 3 + r] = R(r, c);
  xfm[9] = t.x();
  xfm[10] = t.y();
  xfm[11] = t.z();
  rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
}

}  // namespace

uint64_t raySeed(uint64_t seed, uint64_t a, uint64_t b) { return hash3(seed, a, b); }

SceneRenderer::Impl::Impl(const Scene& s) : scene(s) {
  device = rtcNewDevice(nullptr);
  if (!device) throw Error("synth: cannot create the Embree device");
  rtcSetDeviceErrorFunction(device, embreeError, nullptr);
  for (const Mesh& m : scene.meshes) {
    if (m.triangle_material.size() != m.triangles.size()) throw Error("synth: mesh '" + m.name + "' lacks materials");
    if (!m.normals.empty() && m.normals.size() != m.vertices.size())
      throw Error("synth: mesh '" + m.name + "' has " + std::to_string(m.normals.size()) + " vertex normals for " +
                  std::to_string(m.vertices.size()) + " vertices");
    std::vector<Eigen::Vector3f> n(m.triangles.size());
    for (size_t i = 0; i < m.triangles.size(); ++i) {
      const auto& tri = m.triangles[i];
      const Eigen::Vector3f e1 = m.vertices[static_cast<size_t>(tri[1])] - m.vertices[static_cast<size_t>(tri[0])];
      const Eigen::Vector3f e2 = m.vertices[static_cast<size_t>(tri[2])] - m.vertices[static_cast<size_t>(tri[0])];
      const Eigen::Vector3f c = e1.cross(e2);
      n[i] = c.norm() > 0 ? c.normalized() : Eigen::Vector3f::UnitZ();
    }
    mesh_normals.push_back(std::move(n));
  }
  object_R.resize(scene.objects.size(), Eigen::Matrix3f::Identity());
  object_t.resize(scene.objects.size(), Eigen::Vector3f::Zero());
  static_scene = rtcNewScene(device);
  rtcSetSceneBuildQuality(static_scene, RTC_BUILD_QUALITY_HIGH);
  top = rtcNewScene(device);
  rtcSetSceneFlags(top, RTC_SCENE_FLAG_DYNAMIC);
  rtcSetSceneBuildQuality(top, RTC_BUILD_QUALITY_LOW);
  model_scenes.assign(scene.meshes.size(), nullptr);
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& o = scene.objects[i];
    if (o.mesh >= scene.meshes.size()) throw Error("synth: object references a missing mesh");
    const Mesh& mesh = scene.meshes[o.mesh];
    if (mesh.triangles.empty()) continue;
    if (!o.moving) {
      object_R[i] = o.pose.rotation().cast<float>();
      object_t[i] = o.pose.translation().cast<float>();
      RTCGeometry g = triangleGeometry(device, mesh, object_R[i], object_t[i]);
      const unsigned id = rtcAttachGeometry(static_scene, g);
      rtcReleaseGeometry(g);
      if (static_geom_object.size() <= id) static_geom_object.resize(id + 1, -1);
      static_geom_object[id] = static_cast<int>(i);
    } else if (!model_scenes[o.mesh]) {
      RTCScene ms = rtcNewScene(device);
      RTCGeometry g = triangleGeometry(device, mesh, Eigen::Matrix3f::Identity(), Eigen::Vector3f::Zero());
      rtcAttachGeometry(ms, g);
      rtcReleaseGeometry(g);
      rtcCommitScene(ms);
      model_scenes[o.mesh] = ms;
    }
  }
  rtcCommitScene(static_scene);
  {
    RTCGeometry inst = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(inst, static_scene);
    setInstanceTransform(inst, Eigen::Matrix3f::Identity(), Eigen::Vector3f::Zero());
    rtcCommitGeometry(inst);
    const unsigned id = rtcAttachGeometry(top, inst);
    rtcReleaseGeometry(inst);
    instance_object.resize(id + 1, -1);
  }
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& o = scene.objects[i];
    if (!o.moving || scene.meshes[o.mesh].triangles.empty()) continue;
    RTCGeometry inst = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(inst, model_scenes[o.mesh]);
    setInstanceTransform(inst, Eigen::Matrix3f::Identity(), Eigen::Vector3f(0, 0, -1000));
    rtcCommitGeometry(inst);
    const unsigned id = rtcAttachGeometry(top, inst);
    rtcReleaseGeometry(inst);
    if (instance_object.size() <= id) instance_object.resize(id + 1, -1);
    instance_object[id] = static_cast<int>(i);
    moving_instance.push_back(id);
    moving_objects.push_back(static_cast<int>(i));
  }
  setTime(0.0);
}

SceneRenderer::Impl::~Impl() {
  if (top) rtcReleaseScene(top);
  if (static_scene) rtcReleaseScene(static_scene);
  for (RTCScene s : model_scenes)
    if (s) rtcReleaseScene(s);
  if (device) rtcReleaseDevice(device);
}

void SceneRenderer::Impl::setTime(double t) {
  if (t == time) return;
  time = t;
  for (size_t k = 0; k < moving_objects.size(); ++k) {
    const size_t i = static_cast<size_t>(moving_objects[k]);
    const SE3 pose = scene.objects[i].poseAt(t);
    object_R[i] = pose.rotation().cast<float>();
    object_t[i] = pose.translation().cast<float>();
    RTCGeometry g = rtcGetGeometry(top, moving_instance[k]);
    setInstanceTransform(g, object_R[i], object_t[i]);
    rtcCommitGeometry(g);
  }
  rtcCommitScene(top);
}

RayHit SceneRenderer::Impl::intersect(const Eigen::Vector3f& org, const Eigen::Vector3f& dir, float tnear,
                                      float tfar) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  alignas(16) RTCRayHit rh;
  rh.ray.org_x = org.x();
  rh.ray.org_y = org.y();
  rh.ray.org_z = org.z();
  rh.ray.dir_x = dir.x();
  rh.ray.dir_y = dir.y();
  rh.ray.dir_z = dir.z();
  rh.ray.tnear = tnear;
  rh.ray.tfar = tfar;
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(top, &ctx, &rh);
  RayHit out;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return out;
  const int object = objectOf(rh.hit.instID[0], rh.hit.geomID);
  if (object < 0) return out;
  out.t = rh.ray.tfar;
  out.object = object;
  out.triangle = static_cast<int>(rh.hit.primID);
  out.u = rh.hit.u;
  out.v = rh.hit.v;
  return out;
}

bool SceneRenderer::Impl::occluded(const Eigen::Vector3f& org, const Eigen::Vector3f& dir, float tnear,
                                   float tfar) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  alignas(16) RTCRay ray;
  ray.org_x = org.x();
  ray.org_y = org.y();
  ray.org_z = org.z();
  ray.dir_x = dir.x();
  ray.dir_y = dir.y();
  ray.dir_z = dir.z();
  ray.tnear = tnear;
  ray.tfar = tfar;
  ray.time = 0.0f;
  ray.mask = 0xFFFFFFFFu;
  ray.id = 0;
  ray.flags = 0;
  rtcOccluded1(top, &ctx, &ray);
  return ray.tfar < 0.0f;
}

void SceneRenderer::Impl::intersect16(const Eigen::Vector3f& org, const Eigen::Vector3f* dirs, const int* valid,
                                      float tnear, float tfar, RayHit* out) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRayHit16 rh;
  alignas(64) int mask[16];
  for (int k = 0; k < 16; ++k) {
    mask[k] = valid[k] ? -1 : 0;
    rh.ray.org_x[k] = org.x();
    rh.ray.org_y[k] = org.y();
    rh.ray.org_z[k] = org.z();
    rh.ray.dir_x[k] = dirs[k].x();
    rh.ray.dir_y[k] = dirs[k].y();
    rh.ray.dir_z[k] = dirs[k].z();
    rh.ray.tnear[k] = tnear;
    rh.ray.tfar[k] = valid[k] ? tfar : -1.0f;
    rh.ray.time[k] = 0.0f;
    rh.ray.mask[k] = 0xFFFFFFFFu;
    rh.ray.id[k] = static_cast<unsigned>(k);
    rh.ray.flags[k] = 0;
    rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
  }
  rtcIntersect16(mask, top, &ctx, &rh);
  for (int k = 0; k < 16; ++k) {
    out[k] = RayHit();
    if (!valid[k] || rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
    const int object = objectOf(rh.hit.instID[0][k], rh.hit.geomID[k]);
    if (object < 0) continue;
    out[k].t = rh.ray.tfar[k];
    out[k].object = object;
    out[k].triangle = static_cast<int>(rh.hit.primID[k]);
    out[k].u = rh.hit.u[k];
    out[k].v = rh.hit.v[k];
  }
}

void SceneRenderer::Impl::occluded16(const Eigen::Vector3f* orgs, const Eigen::Vector3f& dir, const int* valid,
                                     float tfar, bool* blocked) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  // Shadow rays start from scattered points: COHERENT mode made Embree 3.13 (Debian) stall for
  // minutes on some sun directions; INCOHERENT is fast.
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
  alignas(64) RTCRay16 ray;
  alignas(64) int mask[16];
  // Inactive lanes get a copy of an active lane's origin and an empty interval (their data is
  // otherwise uninitialised, and NaNs in masked lanes can stall the packet traversal).
  int first = 0;
  while (first < 16 && !valid[first]) ++first;
  if (first == 16) {
    for (int k = 0; k < 16; ++k) blocked[k] = false;
    return;
  }
  for (int k = 0; k < 16; ++k) {
    mask[k] = valid[k] ? -1 : 0;
    const Eigen::Vector3f& o = valid[k] ? orgs[k] : orgs[first];
    ray.org_x[k] = o.x();
    ray.org_y[k] = o.y();
    ray.org_z[k] = o.z();
    ray.dir_x[k] = dir.x();
    ray.dir_y[k] = dir.y();
    ray.dir_z[k] = dir.z();
    ray.tnear[k] = 0.0f;
    ray.tfar[k] = valid[k] ? tfar : -1.0f;
    ray.time[k] = 0.0f;
    ray.mask[k] = 0xFFFFFFFFu;
    ray.id[k] = static_cast<unsigned>(k);
    ray.flags[k] = 0;
  }
  rtcOccluded16(mask, top, &ctx, &ray);
  for (int k = 0; k < 16; ++k) blocked[k] = valid[k] && ray.tfar[k] < 0.0f;
}

SceneRenderer::SceneRenderer(const Scene& scene) : impl_(std::make_unique<Impl>(scene)) {}
SceneRenderer::~SceneRenderer() = default;
const Scene& SceneRenderer::scene() const { return impl_->scene; }
void SceneRenderer::setTime(double t) { impl_->setTime(t); }
double SceneRenderer::time() const { return impl_->time; }

double SceneRenderer::castRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double max_range) const {
  const RayHit h = impl_->intersect(origin.cast<float>(), direction.normalized().cast<float>(), 0.0f,
                                    static_cast<float>(std::min(max_range, 1e30)));
  return h.hit() ? static_cast<double>(h.t) : std::numeric_limits<double>::infinity();
}

Lighting Lighting::fromSun(double elevation_deg, double azimuth_deg) {
  Lighting l;
  const double e = elevation_deg * M_PI / 180.0, a = azimuth_deg * M_PI / 180.0;
  l.sun_direction = Eigen::Vector3f(static_cast<float>(std::cos(e) * std::cos(a)), static_cast<float>(std::cos(e) * std::sin(a)),
                                    static_cast<float>(std::sin(e)));
  return l;
}

std::vector<double> hdl64Elevations() {
  std::vector<double> e;
  for (int k = 0; k < 32; ++k) e.push_back(2.0 - k / 3.0);           // +2.0 .. -8.33 deg
  for (int k = 0; k < 32; ++k) e.push_back(-8.83 - k * (24.9 - 8.83) / 31.0);  // -8.83 .. -24.9
  return e;
}

}  // namespace riw::synth
