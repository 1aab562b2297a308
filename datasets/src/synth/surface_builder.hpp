#pragma once
// Internal: meshes that follow the ground: grids and walls over road coordinates (s along the
// centre line, l to its left) with a height callback, slabs (walls, hedges, kerb stones) along
// a road, and a few small solids for street furniture. Vertices of a grid are shared between
// its triangles, so the surface has no cracks whatever its relief.
#include <functional>
#include <vector>

#include "mesh_builder.hpp"
#include "road_path.hpp"

namespace riw::synth {

/// Height over road coordinates (s, l).
using SurfaceHeight = std::function<double(double s, double l)>;

/// The samples of [a, b] at most `step` apart, both ends included.
std::vector<double> evenSamples(double a, double b, double step);

/// Triangle grid over s in [s0, s1] (at most ds apart) and the lateral offsets `ls`
/// (ascending), vertices at z = height(s, l).
void roadGrid(MeshBuilder& b, const RoadPath& path, double s0, double s1, double ds, const std::vector<double>& ls,
              const SurfaceHeight& height, uint16_t material);

/// Vertical strip at lateral offset l from z_lo(s, l) to z_hi(s, l), s in [s0, s1].
void roadWall(MeshBuilder& b, const RoadPath& path, double s0, double s1, double ds, double l, const SurfaceHeight& z_lo,
              const SurfaceHeight& z_hi, uint16_t material);

/// Vertical strip across the road at arc length s, l in [l0, l1], from z_lo to z_hi.
void roadEndCap(MeshBuilder& b, const RoadPath& path, double s, double l0, double l1, const SurfaceHeight& z_lo,
                const SurfaceHeight& z_hi, uint16_t material);

/// Closed slab between lateral offsets l0 < l1 along [s0, s1]: top at z_top, sides and ends down
/// to z_bottom. `jitter` (m) displaces the top and side vertices randomly (hedges); 0 = exact.
void roadSlab(MeshBuilder& b, const RoadPath& path, double s0, double s1, double ds, double l0, double l1,
              const SurfaceHeight& z_bottom, const SurfaceHeight& z_top, uint16_t material, double jitter = 0.0,
              Rng* rng = nullptr);

/// Box of half sizes `half` standing on `base` (centre of its bottom face), rotated by yaw.
void standingBox(MeshBuilder& b, const Eigen::Vector3f& base, const Eigen::Vector3f& half, float yaw, uint16_t material);

}  // namespace riw::synth
