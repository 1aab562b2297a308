#include "material_shading.hpp"

#include <riw/datasets/synth/sky.hpp>

#include <algorithm>
#include <cmath>

namespace riw::synth {
namespace {

float smoothstep(float e0, float e1, float x) {
  const float t = std::clamp((x - e0) / (e1 - e0), 0.0f, 1.0f);
  return t * t * (3.0f - 2.0f * t);
}

// Exponent of the coat's sun glint: a sharp reflection of the sun disc (~2.4 deg half width).
constexpr float kGlintShininess = 800.0f;

}  // namespace

Eigen::Vector3f reflectedEnvironment(const Lighting& lighting, const Eigen::Vector3f& sun, const Eigen::Vector3f& r) {
  const float sun_up = std::max(0.0f, sun.z());
  // Albedo ~0.2 surroundings lit by the sky and half the sun; asphalt-like ground in full light.
  const Eigen::Vector3f street = 0.18f * (lighting.ambient + 0.5f * sun_up * lighting.sun_color);
  const Eigen::Vector3f ground = 0.12f * (lighting.ambient + sun_up * lighting.sun_color);
  if (r.z() < 0) return street + (ground - street) * smoothstep(0.0f, 0.25f, -r.z());
  const float up = smoothstep(0.0f, 0.3f, r.z());
  if (up <= 0) return street;
  const Eigen::Vector3f sky = diffuseSkyRadiance(lighting, r).cwiseMin(Eigen::Vector3f::Constant(1.5f));
  return street + (sky - street) * up;
}

Eigen::Vector3f specularRadiance(const Material& m, const Eigen::Vector3f& albedo, const SpecularInput& in,
                                 const Lighting& lighting) {
  Eigen::Vector3f out = Eigen::Vector3f::Zero();
  const float cos_v = std::clamp(-in.n.dot(in.dir), 0.0f, 1.0f);
  const float fresnel = schlickFresnel(cos_v);
  const Eigen::Vector3f h = (in.sun - in.dir).normalized();  // Blinn's half vector
  const float ndh = std::max(0.0f, in.n.dot(h));
  if (in.lit && in.spec_w > 0) {
    // Blinn-Phong lobe; metallic paints colour it with the (normalised) paint colour.
    Eigen::Vector3f tint = Eigen::Vector3f::Ones();
    if (m.metallic > 0) tint += m.metallic * (albedo / std::max(albedo.maxCoeff(), 0.05f) - tint);
    out += lighting.sun_color.cwiseProduct(tint) * (in.spec_w * std::pow(ndh, in.shininess));
  }
  if (m.clearcoat > 0) {
    out += (m.clearcoat * fresnel) * reflectedEnvironment(lighting, in.sun, mirrorDirection(in.n, in.dir));
    if (in.lit) {
      // Energy-normalised Blinn-Phong glint: (s + 8) / (8 pi) (n.h)^s (n.l), the usual
      // normalisation of the Blinn-Phong lobe (Akenine-Moller, Haines, Hoffman: Real-Time Rendering).
      const float ndl = std::max(0.0f, in.n.dot(in.sun));
      const float glint = (kGlintShininess + 8.0f) / (8.0f * static_cast<float>(M_PI)) * std::pow(ndh, kGlintShininess) * ndl;
      out += lighting.sun_color * (m.clearcoat * fresnel * glint);
    }
  } else if (in.spec_w > 0) {  // the sky (sun disc included) along the mirror direction
    const Eigen::Vector3f sky = skyRadiance(lighting, mirrorDirection(in.n, in.dir));
    out += (0.35f * in.spec_w * fresnel) * sky.cwiseMin(Eigen::Vector3f::Constant(1.5f));
  }
  return out;
}

}  // namespace riw::synth
