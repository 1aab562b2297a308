#pragma once
// Internal: the Embree representation of a Scene. The static world is one Embree scene (one
// triangle geometry per static object, vertices in world coordinates), attached to the top
// scene as instance 0 with the identity transform; every moving object is an instance of its
// car model's scene whose transform setTime() updates. Hits resolve to (object, triangle).
#include <embree3/rtcore.h>
#include <riw/datasets/synth/renderer.hpp>

#include <Eigen/Core>
#include <limits>
#include <vector>

namespace riw::synth {

/// What a ray hit.
struct RayHit {
  float t = std::numeric_limits<float>::infinity();  // distance along the unit direction
  int object = -1;                                    // Scene::objects index, -1 = miss
  int triangle = -1;                                  // triangle of the object's mesh
  float u = 0, v = 0;                                 // barycentrics: p = (1-u-v) p0 + u p1 + v p2
  bool hit() const { return object >= 0; }
};

struct SceneRenderer::Impl {
  explicit Impl(const Scene& s);
  ~Impl();

  const Scene& scene;
  RTCDevice device = nullptr;
  RTCScene static_scene = nullptr;
  RTCScene top = nullptr;
  std::vector<RTCScene> model_scenes;          // per Scene::meshes index (moving models only)
  std::vector<int> static_geom_object;         // static geomID -> object index
  std::vector<int> instance_object;            // top-level geomID -> object index (-1 = static)
  std::vector<unsigned> moving_instance;       // per moving object (in order): top geomID
  std::vector<int> moving_objects;             // object indices of the moving objects
  /// Per object: triangle normals in the object frame (shared per mesh) and the current
  /// T_world_object (static: fixed; moving: set by setTime).
  std::vector<std::vector<Eigen::Vector3f>> mesh_normals;  // per mesh
  std::vector<Eigen::Matrix3f> object_R;                   // per object, world_from_object
  std::vector<Eigen::Vector3f> object_t;
  double time = std::numeric_limits<double>::quiet_NaN();

  void setTime(double t);
  /// Closest hit along a unit direction in (tnear, tfar).
  RayHit intersect(const Eigen::Vector3f& org, const Eigen::Vector3f& dir, float tnear, float tfar) const;
  /// Closest hits of 16 rays from one origin (unit directions); lanes with valid[k] == 0 are
  /// skipped and left as misses. One ray packet: much faster for coherent rays.
  void intersect16(const Eigen::Vector3f& org, const Eigen::Vector3f* dirs, const int* valid, float tnear, float tfar,
                   RayHit* out) const;
  /// 16 shadow rays from different origins along one direction: blocked[k] when occluded.
  void occluded16(const Eigen::Vector3f* orgs, const Eigen::Vector3f& dir, const int* valid, float tfar,
                  bool* blocked) const;
  /// True when something blocks the segment (tnear, tfar).
  bool occluded(const Eigen::Vector3f& org, const Eigen::Vector3f& dir, float tnear, float tfar) const;
  /// World-frame unit normal of a hit triangle.
  Eigen::Vector3f worldNormal(const RayHit& h) const {
    const SceneObject& o = scene.objects[static_cast<size_t>(h.object)];
    return object_R[static_cast<size_t>(h.object)] * mesh_normals[o.mesh][static_cast<size_t>(h.triangle)];
  }
  /// World-frame shading normal at a hit: the mesh's vertex normals interpolated with the
  /// hit's barycentrics (smooth car bodies), else `facing`, the face normal turned towards the
  /// viewer. Kept on facing's side and, at silhouettes, bent to face the view ray `dir`.
  Eigen::Vector3f shadingNormal(const RayHit& h, const Eigen::Vector3f& facing, const Eigen::Vector3f& dir) const {
    const Mesh& mesh = scene.meshes[scene.objects[static_cast<size_t>(h.object)].mesh];
    if (mesh.normals.empty()) return facing;
    const Eigen::Vector3i& t = mesh.triangles[static_cast<size_t>(h.triangle)];
    Eigen::Vector3f n = object_R[static_cast<size_t>(h.object)] *
                        ((1.0f - h.u - h.v) * mesh.normals[static_cast<size_t>(t[0])] +
                         h.u * mesh.normals[static_cast<size_t>(t[1])] + h.v * mesh.normals[static_cast<size_t>(t[2])]);
    if (n.dot(facing) < 0) n = -n;
    const float ndv = n.dot(dir);
    if (ndv > -0.02f) n -= (ndv + 0.02f) * dir;
    const float len = n.norm();
    return len > 1e-6f ? Eigen::Vector3f(n / len) : facing;
  }
  /// Object index of an Embree hit (instance id, geometry id); -1 when unknown.
  int objectOf(unsigned inst, unsigned geom) const {
    if (inst < instance_object.size() && instance_object[inst] >= 0) return instance_object[inst];
    if (inst != RTC_INVALID_GEOMETRY_ID && geom < static_geom_object.size()) return static_geom_object[geom];
    return -1;
  }
  uint16_t materialOf(const RayHit& h) const {
    const SceneObject& o = scene.objects[static_cast<size_t>(h.object)];
    return scene.meshes[o.mesh].triangle_material[static_cast<size_t>(h.triangle)];
  }
};

/// Per-ray seeds: a hash of the stream seed, the frame and the ray's index.
uint64_t raySeed(uint64_t seed, uint64_t a, uint64_t b);

}  // namespace riw::synth
