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

float smoothEdge(float d, float width) { return std::clamp(0.5f - d / std::max(width, 1e-4f), 0.0f, 1.0f); }

/// Asphalt wear on the road plane (world xy): repair patches, cracks and manholes. Returns the
/// albedo factor; `manhole` is set where a cast-iron cover is (its own colour).
float asphaltWear(const Eigen::Vector3f& p, float footprint, bool& manhole) {
  manhole = false;
  float f = 1.0f;
  // Patches: at most one rectangle per 7 m cell, darker (fresh) or greyer (old).
  {
    const float cell = 7.0f;
    const int cx = static_cast<int>(std::floor(p.x() / cell)), cy = static_cast<int>(std::floor(p.y() / cell));
    if (hash2(cx, cy, 81u) < 0.3f) {
      const float ox = (cx + 0.2f + 0.6f * hash2(cx, cy, 82u)) * cell, oy = (cy + 0.2f + 0.6f * hash2(cx, cy, 83u)) * cell;
      const float hx = 0.6f + 2.0f * hash2(cx, cy, 84u), hy = 0.5f + 1.4f * hash2(cx, cy, 85u);
      const float d = std::max(std::abs(p.x() - ox) - hx, std::abs(p.y() - oy) - hy);
      const float inside = smoothEdge(d, std::max(footprint, 0.02f));
      const float tone = hash2(cx, cy, 86u) < 0.5f ? 0.72f : 1.3f;
      f *= 1.0f + inside * (tone - 1.0f);
    }
  }
  // Cracks: thin meandering lines along a noise contour, faded out where a pixel is wider
  // than a few of them (they would alias).
  {
    const float w = lodWeight(0.06f, footprint);
    if (w > 0.0f) {
      const float n = fractalNoise(p, 5.0f, 2, 0.0f, 87u);
      const float crack = smoothEdge(std::abs(n - 0.5f) - 0.004f, 0.004f);
      const float where = std::clamp(3.0f * (valueNoise3(p / 9.0f, 88u) - 0.55f), 0.0f, 1.0f);
      f *= 1.0f - 0.45f * w * crack * where;
    }
  }
  // Manholes: round covers (0.32 m radius) in some 23 m cells.
  {
    const float cell = 23.0f;
    const int cx = static_cast<int>(std::floor(p.x() / cell)), cy = static_cast<int>(std::floor(p.y() / cell));
    if (hash2(cx, cy, 89u) < 0.4f) {
      const float ox = (cx + 0.1f + 0.8f * hash2(cx, cy, 90u)) * cell, oy = (cy + 0.1f + 0.8f * hash2(cx, cy, 91u)) * cell;
      const float r = std::hypot(p.x() - ox, p.y() - oy);
      if (r < 0.36f) {
        manhole = r < 0.32f;
        if (!manhole) return f * 1.35f;  // the concrete ring
        // Cast iron with a raised grid pattern.
        const float w = lodWeight(0.08f, footprint);
        const bool bar = std::fmod(std::abs(p.x() - ox) + 0.02f, 0.08f) < 0.025f || std::fmod(std::abs(p.y() - oy) + 0.02f, 0.08f) < 0.025f;
        return bar ? 1.0f + 0.5f * w : 1.0f;
      }
    }
  }
  return f;
}

/// A window pane's colour: dark glass, sometimes lit or with curtains, with a mullion.
Eigen::Vector3f windowGlass(float fu, int col, int row, uint32_t seed) {
  const float h = hash2(col, row, seed);
  Eigen::Vector3f glass = Eigen::Vector3f(0.05f, 0.07f, 0.10f) * (0.6f + 1.2f * h);
  if (h > 0.85f) glass = Eigen::Vector3f(0.55f, 0.48f, 0.30f);               // curtains / lit room
  if (fu > 0.49f && fu < 0.51f) glass = Eigen::Vector3f(0.6f, 0.6f, 0.58f);  // mullion
  return glass;
}

/// Facade of style `style` (see Material::texture_variant) at in-plane (u, z).
Eigen::Vector3f facadeAlbedo(const Material& m, const Eigen::Vector3f& albedo, const Eigen::Vector3f& p,
                             const Eigen::Vector2f& uv, float footprint) {
  const int style = m.texture_variant & 0xF, ground = m.texture_variant >> 4;
  const float c = m.texture_contrast, s = m.texture_scale;
  const float noise = fractalNoise(p, 3.0f, 3, footprint, 41u);
  const float u = uv.x(), z = uv.y();
  const float w = lodWeight(0.3f, footprint);
  Eigen::Vector3f wall;
  switch (style) {
    case 1: {  // plaster with rain streaks
      const float streak = fractalNoise(Eigen::Vector3f(p.x() * 3.0f, p.y() * 3.0f, p.z() * 0.25f), 1.0f, 2, footprint * 3.0f, 44u);
      wall = albedo * (1.0f + c * (noise - 0.5f)) * (1.0f - 0.12f * std::max(0.0f, streak - 0.5f));
      break;
    }
    case 3: {  // precast concrete panels, joints every 3 m x floor
      const float fu = u / 3.0f - std::floor(u / 3.0f), fz = z / 3.0f - std::floor(z / 3.0f);
      const bool joint = fu < 0.008f || fz < 0.01f;
      wall = albedo * (1.0f + c * (noise - 0.5f)) * (joint ? 1.0f - 0.35f * lodWeight(0.05f, footprint) : 1.0f);
      break;
    }
    default:
      wall = albedo * bricks(uv, 1.0f, footprint, 42u) * (1.0f + c * (noise - 0.5f));
  }
  if (z < 0.4f) return wall * 0.55f;  // plinth
  const float floor_h = 3.0f;
  if (z < 3.6f && ground == 1) {  // shop fronts: big windows in modules, a sign band above
    const float module = 4.0f + 1.5f * s;
    const int mcol = static_cast<int>(std::floor(u / module));
    const float fu = u / module - std::floor(u / module);
    if (z > 2.85f && z < 3.45f) {
      const float h = hash2(mcol, 7, 45u);
      const Eigen::Vector3f signs[5] = {{0.55f, 0.08f, 0.06f}, {0.06f, 0.18f, 0.50f}, {0.08f, 0.35f, 0.12f},
                                        {0.75f, 0.62f, 0.12f}, {0.80f, 0.80f, 0.78f}};
      const Eigen::Vector3f sign = signs[static_cast<int>(h * 4.99f)];
      const bool letters = fu > 0.2f && fu < 0.8f && z > 3.0f && z < 3.3f && hash2(static_cast<int>(u * 4.0f), mcol, 46u) > 0.45f;
      return wall + w * ((letters ? Eigen::Vector3f(0.9f, 0.9f, 0.88f) : sign) - wall);
    }
    if (z > 0.5f && z < 2.7f && fu > 0.06f && fu < 0.94f) {
      const bool frame = fu < 0.09f || fu > 0.91f || z < 0.55f || z > 2.65f || (fu > 0.6f && fu < 0.63f);
      if (frame) return wall + w * (Eigen::Vector3f(0.12f, 0.12f, 0.13f) - wall);
      const float h = hash2(mcol, 3, 47u);
      const Eigen::Vector3f inside = Eigen::Vector3f(0.10f, 0.10f, 0.11f) * (0.7f + 0.8f * h) +
                                     Eigen::Vector3f(0.05f, 0.04f, 0.02f) * (z < 1.4f ? 2.0f * h : 0.0f);
      return wall + std::max(w, 0.6f) * (inside - wall);
    }
    return wall;
  }
  if (style == 2 && z >= 0.4f) {  // office curtain wall: glass bands, spandrels, mullions
    const float fz = z / floor_h - std::floor(z / floor_h);
    const float pane = 1.5f * s, fu = u / pane - std::floor(u / pane);
    const int col = static_cast<int>(std::floor(u / pane)), row = static_cast<int>(std::floor(z / floor_h));
    if (fu < 0.03f) return wall + w * (Eigen::Vector3f(0.5f, 0.52f, 0.55f) - wall);  // mullion
    if (fz < 0.28f) return albedo * (0.85f + 0.3f * noise);                            // spandrel panel
    const float h = hash2(col, row, 48u);
    const Eigen::Vector3f glass = Eigen::Vector3f(0.10f, 0.15f, 0.22f) * (0.7f + 0.6f * h + 0.3f * (fz - 0.5f));
    return wall + std::max(w, 0.7f) * (glass - wall);
  }
  const float period = 2.6f * s;
  const float fu = u / period - std::floor(u / period);
  const float fv = z / floor_h - std::floor(z / floor_h);
  const int col = static_cast<int>(std::floor(u / period)), row = static_cast<int>(std::floor(z / floor_h));
  if (ground == 2 && z < 3.0f && (((col % 3) + 3) % 3) == 1) {  // a door every third bay
    const bool door = fu > 0.3f && fu < 0.7f && z < 2.25f;
    const bool surround = !door && fu > 0.27f && fu < 0.73f && z < 2.4f;
    if (surround) return wall + w * (Eigen::Vector3f(0.7f, 0.68f, 0.64f) - wall);
    if (door) {
      const float h = hash2(col, 11, 49u);
      const Eigen::Vector3f wood = h < 0.5f ? Eigen::Vector3f(0.20f, 0.11f, 0.06f) : Eigen::Vector3f(0.07f, 0.09f, 0.12f);
      const bool panel = std::abs(fu - 0.5f) > 0.16f || std::fmod(z, 0.7f) < 0.05f;
      return wall + std::max(w, 0.6f) * (wood * (panel ? 0.75f : 1.0f) - wall);
    }
  }
  const bool narrow = style == 3;  // panel buildings: smaller windows
  const float u0 = narrow ? 0.3f : 0.22f, u1 = narrow ? 0.7f : 0.78f;
  const bool in_window = fu > u0 && fu < u1 && fv > 0.3f && fv < 0.82f;
  const bool frame = !in_window && fu > u0 - 0.04f && fu < u1 + 0.04f && fv > 0.26f && fv < 0.86f;
  const bool sill = style == 1 && !in_window && fu > u0 - 0.06f && fu < u1 + 0.06f && fv > 0.22f && fv < 0.3f;
  if (sill) return wall + w * (Eigen::Vector3f(0.8f, 0.79f, 0.75f) - wall);
  if (frame) return wall + w * (Eigen::Vector3f(0.75f, 0.74f, 0.70f) - wall);
  if (in_window) return wall + std::max(w, 0.6f) * (windowGlass(fu, col, row, 43u) - wall);
  return wall;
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
      bool manhole = false;
      const float wear = asphaltWear(p, footprint, manhole);
      const Eigen::Vector3f base = manhole ? Eigen::Vector3f(0.05f, 0.05f, 0.055f) : albedo;
      return base * wear * (1.0f + c * (1.2f * (coarse - 0.5f) + 1.0f * (grain - 0.5f)));
    }
    case Texture::kMarking: {
      // Paint worn through to the asphalt where a noise field is high, speckled elsewhere.
      const float worn = std::clamp(4.0f * (fractalNoise(p, 1.2f, 3, footprint, 13u) - 0.58f), 0.0f, 1.0f);
      const float speck = fractalNoise(p, 0.25f, 2, footprint, 14u);
      const Eigen::Vector3f paint = albedo * (1.0f + c * 2.0f * (speck - 0.5f));
      return paint + worn * (Eigen::Vector3f(0.10f, 0.10f, 0.11f) - paint);
    }
    case Texture::kGrass: {
      const float leaf = fractalNoise(p, 0.8f, 4, footprint, 61u);
      const float dry = std::clamp(2.5f * (valueNoise3(p / 7.0f, 63u) - 0.5f), 0.0f, 1.0f);
      const float soil = std::clamp(4.0f * (valueNoise3(p / 3.0f, 64u) - 0.78f), 0.0f, 1.0f);
      Eigen::Vector3f g = albedo + dry * (Eigen::Vector3f(0.30f, 0.27f, 0.12f) - albedo);
      g += soil * (Eigen::Vector3f(0.20f, 0.15f, 0.10f) - g);
      return g * (1.0f + c * 2.0f * (leaf - 0.5f));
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
      if (a.z() >= a.x() && a.z() >= a.y()) {  // roof
        const float noise = fractalNoise(p, 3.0f, 3, footprint, 41u);
        return albedo * 0.55f * (0.8f + 0.4f * noise);
      }
      return facadeAlbedo(m, albedo, p, planeCoords(p, n), footprint);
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
