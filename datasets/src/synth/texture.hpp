#pragma once
// Procedural textures: deterministic functions of the object-frame hit point, with a simple
// level of detail (octaves finer than the pixel footprint are faded out to avoid aliasing,
// which would make the image flicker from frame to frame and hurt direct visual odometry).
#include <riw/datasets/synth/scene.hpp>

#include <Eigen/Core>

namespace riw::synth {

/// Textured albedo (linear RGB) of material m with base colour `albedo` at object-frame point p
/// with object-frame normal n. `footprint` is the size of one pixel at the hit (m).
Eigen::Vector3f textureAlbedo(const Material& m, const Eigen::Vector3f& albedo, const Eigen::Vector3f& p,
                              const Eigen::Vector3f& n, float footprint);

/// Smooth value noise in [0, 1] at p (period 1), seeded.
float valueNoise3(const Eigen::Vector3f& p, uint32_t seed);
/// Sum of octaves from `base_period` down to the footprint limit, in [0, 1].
float fractalNoise(const Eigen::Vector3f& p, float base_period, int octaves, float footprint, uint32_t seed);

}  // namespace riw::synth
