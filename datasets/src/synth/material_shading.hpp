#pragma once
// Internal: the specular part of the camera's surface shading (the diffuse part stays in
// camera_render.cpp). Materials with Material::clearcoat > 0 (car paint, glass, lamps) get a
// mirror-like coat: Schlick-Fresnel reflection of the environment and a sharp sun glint; their
// Blinn-Phong lobe takes the paint colour where Material::metallic > 0. Other materials keep
// the older lobe + Fresnel-weighted sky reflection (poles, rails, wet roads).
#include <riw/datasets/synth/renderer.hpp>

#include <Eigen/Core>

namespace riw::synth {

struct SpecularInput {
  Eigen::Vector3f n;        // unit shading normal, facing the viewer
  Eigen::Vector3f dir;      // unit view ray (camera -> point)
  Eigen::Vector3f sun;      // unit direction to the sun
  bool lit = false;         // the sun reaches the point
  float spec_w = 0.0f;      // Blinn-Phong weight (the material's, raised on wet roads)
  float shininess = 32.0f;  // Blinn-Phong exponent
};

/// Mirror direction of the view ray about n.
inline Eigen::Vector3f mirrorDirection(const Eigen::Vector3f& n, const Eigen::Vector3f& dir) {
  return dir - 2.0f * n.dot(dir) * n;
}

/// Schlick's Fresnel factor for F0 = 0.04 (glass, clear coat: n = 1.5) at cos(incidence).
inline float schlickFresnel(float cos_incidence) {
  const float c = 1.0f - cos_incidence;
  return 0.04f + 0.96f * c * c * c * c * c;
}

/// Radiance a coat reflects along the mirror direction r (world, unit): the sky without the sun
/// disc (diffuseSkyRadiance, sky.hpp) above ~17 deg, a dim band of facades, trees and cars at
/// the horizon, and the lit ground below it (no reflection rays are traced).
Eigen::Vector3f reflectedEnvironment(const Lighting& lighting, const Eigen::Vector3f& sun, const Eigen::Vector3f& r);

/// Specular radiance added to the diffuse shading of a point of material m with albedo `albedo`.
Eigen::Vector3f specularRadiance(const Material& m, const Eigen::Vector3f& albedo, const SpecularInput& in,
                                 const Lighting& lighting);

}  // namespace riw::synth
