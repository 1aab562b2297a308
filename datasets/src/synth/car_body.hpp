#pragma once
// Internal: the geometry of one car. The body is lofted: at stations along x a closed
// cross-section (floor, wheel-house step, sill, rounded lower body, shoulder, glass side leaning
// in by the tumblehome, rounded roof edge, crowned roof) is built from a few profiles z(x) and
// joined to its neighbours; flat caps close the ends. Wheels are lathed tyre + recessed rim.
#include <riw/datasets/synth/car_models.hpp>

#include <vector>

#include "mesh_builder.hpp"

namespace riw::synth {

/// A polyline vertex (x, z); `radius` (m along x) rounds the corner with a quadratic Bezier.
struct ProfilePoint {
  float x, z, radius = 0.0f;
};

/// z(x) of a polyline with rounded corners, x strictly increasing; clamped outside its ends.
class RoundedProfile {
 public:
  RoundedProfile() = default;
  explicit RoundedProfile(std::vector<ProfilePoint> points);
  float at(float x) const;
  /// x where the profile bends (corners and their rounding ranges): loft stations.
  std::vector<float> keyStations() const;

 private:
  float linear(float x) const;
  std::vector<ProfilePoint> p_;
};

struct Interval {
  float x0 = 0, x1 = 0;
  bool contains(float x) const { return x > x0 && x < x1; }
  bool empty() const { return x1 <= x0; }
};

struct WheelSpec {
  float x;              // axle position
  float radius, width;  // tyre
};

/// Everything that shapes one body (object frame, metres).
struct CarBodySpec {
  float length = 4.5f;
  RoundedProfile half_width;   // plan half-width before the end rounding
  RoundedProfile top;          // silhouette: bumper top, bonnet, windscreen, roof, rear window, boot
  RoundedProfile shoulder;     // belt line (bottom of the glass) and bonnet / boot edges
  RoundedProfile floor;        // underbody
  float tumblehome = 0.3f;     // greenhouse inward lean (m per m of height)
  std::vector<Interval> side_glass;  // side windows (gaps between them are pillars)
  Interval windscreen, rear_window;  // glass on the top surface
  Interval bed_cover;                // top surface in trim (pickup)
  Interval cargo_box;                // body in the cargo material (box truck)
  float cladding = 0.0f;             // lower body in trim up to this height (SUV)
  float front_round = 0.35f, front_inset = 0.15f;  // plan corner rounding (length along x, inset)
  float rear_round = 0.3f, rear_inset = 0.12f;
  float edge_round = 0.08f;          // rounding of the top and bottom edges of the ends
  std::vector<float> creases;        // stations where the surface folds sharply
  std::vector<WheelSpec> wheels;     // one per axle (both sides are built)
};

/// The body's cross-section at x after the end rounding.
struct Section {
  float x, floor, sill, half_width, shoulder, top, tumblehome;
};
Section sectionAt(const CarBodySpec& spec, float x);

/// Lofted body with end caps; the decals (lights, plates, grille) go on the caps.
void addLoftedBody(MeshBuilder& b, const CarBodySpec& spec, const CarMaterials& m);
/// Tyre (rounded tread, sidewalls) and recessed rim, axle along y, touching z = 0.
void addWheel(MeshBuilder& b, const Eigen::Vector3f& centre, float outward_sign, float radius, float width,
              const CarMaterials& m);
/// Area-weighted vertex normals (faces sharing a vertex index are smoothed together).
void computeVertexNormals(Mesh& mesh);

}  // namespace riw::synth
