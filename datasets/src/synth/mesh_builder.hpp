#pragma once
// Small triangle-mesh construction helpers: boxes, prisms, cylinders, blobs, road ribbons
// (the car models are in car_models.hpp).
#include <riw/datasets/synth/scene.hpp>

#include <Eigen/Core>
#include <array>

#include "random.hpp"
#include "road_path.hpp"

namespace riw::synth {

class MeshBuilder {
 public:
  explicit MeshBuilder(Mesh& mesh) : mesh_(mesh) {}
  uint32_t vertex(const Eigen::Vector3f& v);
  void triangle(uint32_t a, uint32_t b, uint32_t c, uint16_t material);
  /// Quad a-b-c-d (in order around the face).
  void quad(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c, const Eigen::Vector3f& d,
            uint16_t material);
  /// Hexahedron from its 8 corners: bottom 0-3 then top 4-7 (same order around); one material
  /// per face: [bottom, top, side01, side12, side23, side30].
  void hexahedron(const std::array<Eigen::Vector3f, 8>& c, const std::array<uint16_t, 6>& materials);
  /// Axis-aligned box (in the mesh frame) rotated by yaw about its centre's vertical axis.
  void box(const Eigen::Vector3f& center, const Eigen::Vector3f& half, float yaw, uint16_t material);
  /// Cylinder along an axis: circle of `radius` around `base` in the plane normal to `axis`.
  void cylinder(const Eigen::Vector3f& base, const Eigen::Vector3f& axis, float radius, int segments, uint16_t material);
  /// A lumpy closed blob (tree crown): subdivided octahedron with radial jitter.
  void blob(const Eigen::Vector3f& center, const Eigen::Vector3f& radii, int subdivisions, float jitter, Rng& rng,
            uint16_t material);
  /// Ribbon over a centre line between lateral offsets l0 < l1 at height z, s in [s0, s1].
  void ribbon(const RoadPath& path, double s0, double s1, double l0, double l1, float z, double step,
              uint16_t material);
  /// Vertical wall along a centre line at lateral offset l from z0 to z1.
  void wall(const RoadPath& path, double s0, double s1, double l, float z0, float z1, double step, uint16_t material);

 private:
  Mesh& mesh_;
};

/// Sets Mesh::center / half_extent from the vertices.
void finalizeBounds(Mesh& mesh);

}  // namespace riw::synth
