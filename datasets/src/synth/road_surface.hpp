#pragma once
// Internal: the height of the synthetic world's ground. One smooth elevation field h(x, y)
// (a few long plane waves, so every road and the terrain agree where they meet) carries the
// slopes; each road adds its cross-section on top:
//   carriageway  z = h(x, y) - w(s) * camber * |l| + roughness(x, y)     (crowned, cross-fall)
//   kerb         vertical face of kerb_height at |l| = carriageway half width
//   sidewalk     kerb top + sidewalk_fall * (|l| - half width)            (drains to the gutter)
// w(s) fades the camber to 0 inside crossings (both crossing roads then have z = h there).
// Vehicles stand on the smooth part (no roughness: the suspension filters it): their height,
// pitch and roll come from the surface under their four wheels.
#include <riw/core/se3.hpp>

#include <Eigen/Core>
#include <vector>

#include "random.hpp"
#include "road_path.hpp"

namespace riw::synth {

/// Sum of plane waves A sin(k . p + phase): smooth hills whose steepest slope is at most the sum
/// of A |k| (the grade budget).
class ElevationField {
 public:
  ElevationField() = default;
  /// `count` waves with wavelengths in [wavelength_min, wavelength_max] and random directions;
  /// their amplitudes share `max_grade` (so |grad h| <= max_grade everywhere).
  ElevationField(Rng& rng, double max_grade, double wavelength_min, double wavelength_max, int count);
  /// Adds A sin(k . p + phase) (tests build planes and single hills with it).
  void addWave(const Eigen::Vector2d& k, double amplitude, double phase) { waves_.push_back({k, amplitude, phase}); }
  double height(const Eigen::Vector2d& p) const;
  Eigen::Vector2d gradient(const Eigen::Vector2d& p) const;
  /// The bound on |gradient| (sum of A |k|).
  double maxGrade() const;

 private:
  struct Wave {
    Eigen::Vector2d k;
    double amplitude, phase;
  };
  std::vector<Wave> waves_;
};

/// Cross-section and relief parameters (from ScenarioConfig).
struct SurfaceParams {
  double camber = 0.02;          // cross-fall of the carriageway from the crown (2 %)
  double camber_ramp = 12.0;     // m over which the camber returns after a crossing
  double roughness = 0.006;      // m, amplitude of the road's micro-relief
  double sidewalk_fall = 0.015;  // sidewalk rises this much per m away from the kerb
  double terrain_relief = 0.05;  // m, amplitude of the grass relief
  double terrain_offset = -0.04; // m, natural terrain level relative to h
};

class RoadSurface {
 public:
  RoadSurface() = default;
  RoadSurface(ElevationField field, const SurfaceParams& params, uint64_t seed)
      : field_(std::move(field)), params_(params), seed_(seed) {}

  const ElevationField& field() const { return field_; }
  const SurfaceParams& params() const { return params_; }
  double elevation(const Eigen::Vector2d& p) const { return field_.height(p); }
  /// Road micro-relief at p (m, zero mean, |r| <= roughness).
  double roughness(const Eigen::Vector2d& p) const;
  /// Grass relief at p (m, zero mean, |r| <= terrain_relief).
  double terrainRelief(const Eigen::Vector2d& p) const;
  /// Natural terrain height at p (before it is pressed down along the roads).
  double naturalTerrain(const Eigen::Vector2d& p) const {
    return elevation(p) + params_.terrain_offset + terrainRelief(p);
  }

  /// Camber weight w(s) in [0, 1]: 0 inside the road's crossings, 1 a ramp away from them.
  double camberWeight(const Road& road, double s) const;
  /// Smooth carriageway height at (s, l) (no roughness); beyond the carriageway the cross-fall
  /// stops growing (the gutter line).
  double carriageHeight(const Road& road, double s, double l) const;
  /// Carriageway surface with micro-relief (what the road mesh is built from).
  double roadHeight(const Road& road, double s, double l) const;
  /// Kerb-top / sidewalk height at |l| >= the carriageway half width (roads with sidewalks).
  double sidewalkHeight(const Road& road, double s, double l) const;

  /// T_world_vehicle of a vehicle centred at (s, l) heading along the road (or against it):
  /// z, pitch and roll from the smooth surface under wheels +-half_wheelbase, +-half_track.
  SE3 vehiclePose(const Road& road, double s, double l, bool forward, double half_wheelbase = 1.35,
                  double half_track = 0.78) const;

 private:
  ElevationField field_;
  SurfaceParams params_;
  uint64_t seed_ = 0;
};

}  // namespace riw::synth
