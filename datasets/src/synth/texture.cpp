#include "texture.hpp"

#include <algorithm>
#include <cmath>


namespace riw::synth {
namespace {

/// Cheap integer lattice hash (a few multiply-xorshift rounds) -> [0, 1).
float latticeValue(int x, int y, int z, uint32_t seed) {
  uint32_t h = static_cast<uint32_t>(x) * 0x8DA6B343u ^ static_cast<uint32_t>(y) * 0xD8163841u ^
               static_cast<uint32_t>(z) * 0xCB1AB31Fu ^ seed * 0x9E3779B9u;
  h ^= h >> 16;
  h *= 0x7FEB352Du;
  h ^= h >> 15;
  h *= 0x846CA68Bu;
  h ^= h >> 16;
  return static_cast<float>(h >> 8) * (1.0f / 16777216.0f);
}
float smooth(float t) { return t * t * (3.0f - 2.0f * t); }
float hash2(int a, int b, uint32_t seed) { return latticeValue(a, b, 7919, seed); }

/// 1 where the pattern of period `period` is resolvable (footprint well below it), 0 where a
/// pixel averages many periods.
float lodWeight(float period, float footprint) {
  const float r = footprint / period;
  return std::clamp(1.5f - 2.5f * r, 0.0f, 1.0f);
}

/// The two in-plane coordinates of a face: (along, up) for walls, (x, y) for horizontal faces.
Eigen::Vector2f planeCoords(const Eigen::Vector3f& p, const Eigen::Vector3f& n) {
  const Eigen::Vector3f a = n.cwiseAbs();
  if (a.z() >= a.x() && a.z() >= a.y()) return {p.x(), p.y()};
  if (a.x() >= a.y()) return {p.y(), p.z()};
  return {p.x(), p.z()};
}

/// Running-bond bricks: returns the albedo factor (mortar lighter, bricks varied).
float bricks(const Eigen::Vector2f& uv, float scale, float footprint, uint32_t seed) {
  const float bw = 0.24f * scale, bh = 0.08f * scale, mortar = 0.012f * scale;
  const float w = lodWeight(bh, footprint);
  if (w <= 0.0f) return 1.0f;
  const float row = std::floor(uv.y() / bh);
  const float shift = (static_cast<int>(row) & 1) ? 0.5f * bw : 0.0f;
  const float col = std::floor((uv.x() + shift) / bw);
  const float fu = uv.x() + shift - col * bw, fv = uv.y() - row * bh;
  float f;
  if (fu < mortar || fv < mortar) {
    f = 1.35f;
  } else {
    f = 0.8f + 0.4f * hash2(static_cast<int>(col), static_cast<int>(row), seed);
  }
  return 1.0f + w * (f - 1.0f);
}

}  // namespace

float valueNoise3(const Eigen::Vector3f& p, uint32_t seed) {
  const float fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
  const int x = static_cast<int>(fx), y = static_cast<int>(fy), z = static_cast<int>(fz);
  const float tx = smooth(p.x() - fx), ty = smooth(p.y() - fy), tz = smooth(p.z() - fz);
  auto lerp = [](float a, float b, float t) { return a + (b - a) * t; };
  const float c00 = lerp(latticeValue(x, y, z, seed), latticeValue(x + 1, y, z, seed), tx);
  const float c10 = lerp(latticeValue(x, y + 1, z, seed), latticeValue(x + 1, y + 1, z, seed), tx);
  const float c01 = lerp(latticeValue(x, y, z + 1, seed), latticeValue(x + 1, y, z + 1, seed), tx);
  const float c11 = lerp(latticeValue(x, y + 1, z + 1, seed), latticeValue(x + 1, y + 1, z + 1, seed), tx);
  return lerp(lerp(c00, c10, ty), lerp(c01, c11, ty), tz);
}

float fractalNoise(const Eigen::Vector3f& p, float base_period, int octaves, float footprint, uint32_t seed) {
  float sum = 0.0f, norm = 0.0f, amp = 1.0f, period = base_period;
  for (int o = 0; o < octaves; ++o) {
    const float w = lodWeight(period, footprint) * amp;
    sum += w * valueNoise3(p / period, seed + 101u * static_cast<uint32_t>(o)) + (amp - w) * 0.5f;
    norm += amp;
    amp *= 0.55f;
    period *= 0.5f;
  }
  return sum / norm;
}

Eigen::Vector3f textureAlbedo(const Material& m, const Eigen::Vector3f& albedo, const Eigen::Vector3f& p,
                              const Eigen::Vector3f& n, float footprint) {
  const float c = m.texture_contrast;
  const float s = m.texture_scale;
  switch (m.texture) {
    case Texture::kNone:
      return albedo;
    case Texture::kAsphalt: {
      const float coarse = fractalNoise(p, 6.0f * s, 3, footprint, 11u);
      const float grain = fractalNoise(p, 0.35f * s, 3, footprint, 12u);
      return albedo * (1.0f + c * (1.2f * (coarse - 0.5f) + 1.0f * (grain - 0.5f)));
    }
    case Texture::kConcrete: {
      const Eigen::Vector2f uv = planeCoords(p, n);
      const float slab = 0.6f * s;
      const float w = lodWeight(slab * 0.2f, footprint);
      const float gu = uv.x() / slab - std::floor(uv.x() / slab), gv = uv.y() / slab - std::floor(uv.y() / slab);
      const bool joint = gu < 0.04f || gv < 0.04f;
      const float tone = 0.9f + 0.2f * hash2(static_cast<int>(std::floor(uv.x() / slab)),
                                             static_cast<int>(std::floor(uv.y() / slab)), 21u);
      const float speck = fractalNoise(p, 0.3f, 2, footprint, 22u);
      const float f = (joint ? 0.7f : tone) * (1.0f + 0.6f * (speck - 0.5f));
      return albedo * (1.0f + 2.0f * c * w * (f - 1.0f));
    }
    case Texture::kBricks: {
      const Eigen::Vector2f uv = planeCoords(p, n);
      const float noise = fractalNoise(p, 2.0f, 2, footprint, 31u);
      return albedo * bricks(uv, s, footprint, 32u) * (1.0f + c * (noise - 0.5f));
    }
    case Texture::kFacade: {
      const Eigen::Vector3f a = n.cwiseAbs();
      const Eigen::Vector2f uv = planeCoords(p, n);
      const float noise = fractalNoise(p, 3.0f, 3, footprint, 41u);
      Eigen::Vector3f wall = albedo * bricks(uv, 1.0f, footprint, 42u) * (1.0f + c * (noise - 0.5f));
      if (a.z() >= a.x() && a.z() >= a.y()) return albedo * 0.55f * (0.8f + 0.4f * noise);  // roof
      const float floor_h = 3.0f, period = 2.6f * s;
      const float fu = uv.x() / period - std::floor(uv.x() / period);
      const float fv = uv.y() / floor_h - std::floor(uv.y() / floor_h);
      const int col = static_cast<int>(std::floor(uv.x() / period)), row = static_cast<int>(std::floor(uv.y() / floor_h));
      if (uv.y() < 0.4f) return wall * 0.55f;  // plinth
      const bool in_window = fu > 0.22f && fu < 0.78f && fv > 0.3f && fv < 0.82f;
      const bool frame = !in_window && fu > 0.18f && fu < 0.82f && fv > 0.26f && fv < 0.86f;
      const float w = lodWeight(0.3f, footprint);
      if (frame) return wall + w * (Eigen::Vector3f(0.75f, 0.74f, 0.70f) - wall);
      if (in_window) {
        const float h = hash2(col, row, 43u);
        Eigen::Vector3f glass = Eigen::Vector3f(0.05f, 0.07f, 0.10f) * (0.6f + 1.2f * h);
        if (h > 0.85f) glass = Eigen::Vector3f(0.55f, 0.48f, 0.30f);  // curtains / lit room
        if (fu > 0.49f && fu < 0.51f) glass = Eigen::Vector3f(0.6f, 0.6f, 0.58f);  // mullion
        return wall + std::max(w, 0.6f) * (glass - wall);
      }
      return wall;
    }
    case Texture::kBark: {
      const Eigen::Vector3f q(p.x() * 8.0f, p.y() * 8.0f, p.z() * 0.6f);
      const float streak = fractalNoise(q, 1.0f, 3, footprint * 8.0f, 51u);
      return albedo * (1.0f + c * 1.6f * (streak - 0.5f));
    }
    case Texture::kFoliage: {
      const float leaf = fractalNoise(p, 0.8f, 4, footprint, 61u);
      const float big = valueNoise3(p / 2.5f, 62u);
      return albedo.cwiseProduct(Eigen::Vector3f(0.9f + 0.3f * big, 1.0f, 0.9f)) * (1.0f + c * 2.0f * (leaf - 0.5f));
    }
    case Texture::kGlass: {
      const float sky = std::clamp(0.5f + 0.5f * n.z(), 0.0f, 1.0f);
      return albedo * (0.8f + 0.5f * sky);
    }
    case Texture::kNoise: {
      const float v = fractalNoise(p, 1.0f * s, 4, footprint, 71u);
      return albedo * (1.0f + c * 2.0f * (v - 0.5f));
    }
  }
  return albedo;
}

}  // namespace riw::synth
