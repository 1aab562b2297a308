// Sky radiance (Perez-shaped gradient, circumsolar glow, procedural clouds) and the per-scene
// daylight sampler. See sky.hpp for the model and its references.
#include <riw/datasets/synth/sky.hpp>

#include <riw/core/config.hpp>
#include <riw/datasets/synth/renderer.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "random.hpp"

namespace riw::synth {
namespace {

constexpr double kDegToRad = M_PI / 180.0;
constexpr float kAureole = 0.08f;   // circumsolar glow per unit sun colour
constexpr float kCloudFrequency = 0.35f;  // base octave, cycles per cloud-layer height
constexpr int kCloudOctaves = 4;

float luminance(const Eigen::Vector3f& c) { return 0.2126f * c.x() + 0.7152f * c.y() + 0.0722f * c.z(); }
float smoothstep(float e0, float e1, float x) {
  const float t = std::clamp((x - e0) / (e1 - e0), 0.0f, 1.0f);
  return t * t * (3.0f - 2.0f * t);
}

/// Integer lattice hash (multiply-xorshift rounds) -> [0, 1).
float lattice(int x, int y, uint32_t seed) {
  uint32_t h = static_cast<uint32_t>(x) * 0x8DA6B343u ^ static_cast<uint32_t>(y) * 0xD8163841u ^ seed * 0x9E3779B9u;
  h ^= h >> 16;
  h *= 0x7FEB352Du;
  h ^= h >> 15;
  h *= 0x846CA68Bu;
  h ^= h >> 16;
  return static_cast<float>(h >> 8) * (1.0f / 16777216.0f);
}

float valueNoise(float x, float y, uint32_t seed) {
  const float fx = std::floor(x), fy = std::floor(y);
  const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
  const float tx = smoothstep(0.0f, 1.0f, x - fx), ty = smoothstep(0.0f, 1.0f, y - fy);
  const float a = lattice(ix, iy, seed), b = lattice(ix + 1, iy, seed);
  const float c = lattice(ix, iy + 1, seed), d = lattice(ix + 1, iy + 1, seed);
  const float ab = a + (b - a) * tx, cd = c + (d - c) * tx;
  return ab + (cd - ab) * ty;
}

/// Fractal sum of kCloudOctaves octaves (gain 1/2, lacunarity 2), normalised to [0, 1).
float cloudNoise(float x, float y, uint32_t seed) {
  float sum = 0.0f, amp = 1.0f, norm = 0.0f, f = 1.0f;
  for (int k = 0; k < kCloudOctaves; ++k) {
    // rotate each octave a little so the lattice axes do not line up
    const float u = f * (0.8f * x - 0.6f * y) + 17.3f * static_cast<float>(k);
    const float v = f * (0.6f * x + 0.8f * y) - 9.1f * static_cast<float>(k);
    sum += amp * valueNoise(u, v, seed + static_cast<uint32_t>(k));
    norm += amp;
    amp *= 0.5f;
    f *= 2.0f;
  }
  return sum / norm;
}

/// Noise level above which a share `cover` of the layer lies: the empirical quantiles of
/// cloudNoise (the fractal sum is bell-shaped, so a fixed threshold would not give the cover).
float cloudThreshold(float cover) {
  static const std::array<float, 65> table = [] {
    std::vector<float> s;
    Rng rng(0xC10D5ull);
    for (int i = 0; i < 16384; ++i)
      s.push_back(cloudNoise(static_cast<float>(rng.uniform(0, 1000)), static_cast<float>(rng.uniform(0, 1000)), 7u));
    std::sort(s.begin(), s.end());
    std::array<float, 65> t{};
    for (size_t k = 0; k < t.size(); ++k) t[k] = s[std::min(s.size() - 1, k * (s.size() - 1) / 64)];
    return t;
  }();
  const float q = std::clamp(1.0f - cover, 0.0f, 1.0f) * 64.0f;  // quantile 1 - cover
  const int i = std::min(static_cast<int>(q), 63);
  return table[static_cast<size_t>(i)] + (q - static_cast<float>(i)) * (table[static_cast<size_t>(i) + 1] - table[static_cast<size_t>(i)]);
}

Eigen::Vector3f mix(const Eigen::Vector3f& a, const Eigen::Vector3f& b, float t) { return a + (b - a) * t; }

}  // namespace

void SkyConfig::read(ConfigReader r) {
  r.get("randomize", randomize);
  r.get("elevation_min_deg", elevation_min_deg, 5.0, 90.0);
  r.get("elevation_max_deg", elevation_max_deg, elevation_min_deg, 90.0);
  r.get("turbidity_min", turbidity_min, 1.7, 10.0);
  r.get("turbidity_max", turbidity_max, turbidity_min, 10.0);
  r.get("sun_intensity_min", sun_intensity_min, 0.0, 10.0);
  r.get("sun_intensity_max", sun_intensity_max, sun_intensity_min, 10.0);
  r.get("cloud_probability", cloud_probability, 0.0, 1.0);
  r.get("cloud_cover_min", cloud_cover_min, 0.0, 1.0);
  r.get("cloud_cover_max", cloud_cover_max, cloud_cover_min, 1.0);
  r.get("diffuse_fraction", diffuse_fraction, 0.0, 0.9);
  r.get("sky_view_factor", sky_view_factor, 0.0, 1.0);
  r.get("surround_albedo", surround_albedo, 0.0, 1.0);
  r.get("auto_exposure", auto_exposure);
}

double relativeAirMass(double h) {
  h = std::clamp(h, 0.0, 90.0);
  return 1.0 / (std::sin(h * kDegToRad) + 0.50572 * std::pow(h + 6.07995, -1.6364));
}

Eigen::Vector3f atmosphericTransmittance(double elevation_deg, double turbidity) {
  const auto rayleigh = [](double l) {
    const double l2 = 1.0 / (l * l), l4 = l2 * l2;
    return 0.008569 * l4 * (1.0 + 0.0113 * l2 + 0.00013 * l4);
  };
  const double lambda[3] = {0.610, 0.550, 0.465};
  const double haze550 = std::max(0.0, turbidity - 1.0) * rayleigh(0.550);
  const double m = relativeAirMass(elevation_deg);
  Eigen::Vector3f t;
  for (int c = 0; c < 3; ++c) {
    const double tau = rayleigh(lambda[c]) + haze550 * std::pow(lambda[c] / 0.550, -1.3);
    t[c] = static_cast<float>(std::exp(-m * tau));
  }
  return t;
}

double zenithLuminance(double elevation_deg, double T) {
  const double theta_s = (90.0 - std::clamp(elevation_deg, 0.0, 90.0)) * kDegToRad;
  const double chi = (4.0 / 9.0 - T / 120.0) * (M_PI - 2.0 * theta_s);
  return (4.0453 * T - 4.9710) * std::tan(chi) - 0.2155 * T + 2.4192;
}

float skyGradation(float dir_z, float T) {
  if (dir_z <= 0.0f) return 0.0f;
  const float B = -0.3554f * T + 0.4275f;
  return std::exp(B * (1.0f / std::max(dir_z, 1e-3f) - 1.0f));
}

float circumsolar(float cos_gamma, float T) {
  const float C = -0.0227f * T + 5.3251f, D = 0.1206f * T - 2.5771f, E = -0.0670f * T + 0.3703f;
  const float c = std::clamp(cos_gamma, -1.0f, 1.0f);
  return C * std::exp(D * std::acos(c)) + E * c * c;
}

float cloudDensity(const Lighting& l, const Eigen::Vector3f& d) {
  if (l.cloud_cover <= 0.0f || d.z() < 0.015f) return 0.0f;
  // The layer at unit height: a direction meets it at (x, y) / z. Its clouds shrink with
  // distance (perspective) and, low over the horizon, vanish into the haze.
  const uint32_t seed = static_cast<uint32_t>(l.cloud_seed ^ (l.cloud_seed >> 32));
  const float ox = static_cast<float>(seed & 0xFFFu) * 0.37f, oy = static_cast<float>((seed >> 12) & 0xFFFu) * 0.41f;
  const float x = d.x() / d.z() * kCloudFrequency + ox, y = d.y() / d.z() * kCloudFrequency + oy;
  const float n = cloudNoise(x, y, seed);
  const float t = cloudThreshold(l.cloud_cover);
  return smoothstep(t, t + 0.2f, n) * smoothstep(0.015f, 0.09f, d.z());
}

Eigen::Vector3f diffuseSkyRadiance(const Lighting& l, const Eigen::Vector3f& d) {
  const float T = l.turbidity;
  Eigen::Vector3f c = mix(l.sky_horizon, l.sky_zenith, skyGradation(d.z(), T));
  const float cs = d.dot(l.sun_direction);
  const Eigen::Vector3f glow = l.sun_color * (kAureole * circumsolar(cs, T));
  const float density = cloudDensity(l, d);
  if (density <= 0.0f) return c + glow;
  const Eigen::Vector3f top = 0.5f * l.sun_color + Eigen::Vector3f::Constant(0.75f * luminance(l.sky_horizon));
  const Eigen::Vector3f cloud = top * (1.0f - 0.45f * density * density);
  const float alpha = std::min(1.0f, 1.6f * density);
  return mix(c, cloud, alpha) + glow * (1.0f - 0.5f * alpha);  // the glow shines through thin cloud
}

Eigen::Vector3f skyRadiance(const Lighting& l, const Eigen::Vector3f& d) {
  Eigen::Vector3f c = diffuseSkyRadiance(l, d);
  const float cs = std::max(0.0f, d.dot(l.sun_direction));
  if (cs > 0.98f) c += l.sun_color * (3.0f * std::pow(cs, 800.0f) * (1.0f - std::min(1.0f, 1.6f * cloudDensity(l, d))));
  return c;
}

Eigen::Vector3f skyIrradiance(const Lighting& l, int n) {
  // Cosine-weighted stratified directions: sin^2(theta) = u1, phi = 2 pi u2; the mean of the
  // radiance over them is E / pi.
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < 2 * n; ++j) {
      const double u1 = (i + 0.5) / n, u2 = (j + 0.5) / (2.0 * n);
      const double s = std::sqrt(u1), phi = 2.0 * M_PI * u2;
      const Eigen::Vector3f d(static_cast<float>(s * std::cos(phi)), static_cast<float>(s * std::sin(phi)),
                              static_cast<float>(std::sqrt(1.0 - u1)));
      sum += diffuseSkyRadiance(l, d).cast<double>();
    }
  return (sum / (2.0 * n * n)).cast<float>();
}

Lighting Lighting::fromDaylight(const SunDefaults& d) {
  Lighting l = fromSun(d.elevation_deg, d.azimuth_deg);
  l.sun_color = d.sun_color;
  l.ambient = d.ambient;
  l.sky_zenith = d.sky_zenith;
  l.sky_horizon = d.sky_horizon;
  l.turbidity = static_cast<float>(d.turbidity);
  l.cloud_cover = static_cast<float>(d.cloud_cover);
  l.cloud_seed = d.cloud_seed;
  l.exposure = static_cast<float>(d.exposure);
  return l;
}

namespace {

/// Sun and sky colours of `p` (no ambient, no exposure yet) and the open sky's irradiance.
struct SunAndSky {
  SunDefaults daylight;
  Eigen::Vector3f open_sky;  // skyIrradiance
  Eigen::Vector3f sun_h;     // direct irradiance on a horizontal surface
};

SunAndSky sunAndSky(const DaylightParams& p) {
  SunAndSky out;
  SunDefaults& s = out.daylight;
  s.elevation_deg = p.elevation_deg;
  s.azimuth_deg = p.azimuth_deg;
  s.turbidity = p.turbidity;
  s.cloud_cover = p.cloud_cover;
  s.cloud_seed = p.cloud_seed;
  const Eigen::Vector3f t = atmosphericTransmittance(p.elevation_deg, p.turbidity);
  const Eigen::Vector3f t_ref = atmosphericTransmittance(kReferenceElevationDeg, kReferenceTurbidity);
  s.sun_color = Lighting{}.sun_color.cwiseProduct(t).cwiseQuotient(t_ref) * static_cast<float>(p.sun_intensity);
  // Clear skies are deep blue overhead; haze pales the zenith and whitens the horizon.
  const float haze = static_cast<float>(std::clamp((p.turbidity - 2.0) / 4.0, 0.0, 1.0));
  const float bright = static_cast<float>(zenithLuminance(p.elevation_deg, p.turbidity) /
                                          zenithLuminance(kReferenceElevationDeg, p.turbidity));
  s.sky_zenith = mix({0.05f, 0.18f, 0.75f}, {0.28f, 0.40f, 0.70f}, haze) * bright;
  s.sky_horizon = mix({0.50f, 0.66f, 0.92f}, {0.80f, 0.84f, 0.90f}, haze) * bright;
  out.open_sky = skyIrradiance(Lighting::fromDaylight(s));
  out.sun_h = s.sun_color * static_cast<float>(std::max(0.0, std::sin(p.elevation_deg * kDegToRad)));
  return out;
}

}  // namespace

float skyIrradianceScale(const SkyConfig& config) {
  const SunAndSky ref = sunAndSky(DaylightParams{});
  const double f = std::clamp(config.diffuse_fraction, 0.0, 0.95);
  return static_cast<float>(f / (1.0 - f) * luminance(ref.sun_h) / std::max(luminance(ref.open_sky), 1e-6f));
}

SunDefaults makeDaylight(const DaylightParams& p, const SkyConfig& config) {
  const float k = skyIrradianceScale(config);
  const float svf = static_cast<float>(config.sky_view_factor), rho = static_cast<float>(config.surround_albedo);
  const auto ambient = [&](const SunAndSky& l) {
    const Eigen::Vector3f diffuse = k * l.open_sky;
    return Eigen::Vector3f(svf * diffuse + (1.0f - svf) * rho * (l.sun_h + diffuse));
  };
  SunAndSky l = sunAndSky(p);
  SunDefaults s = l.daylight;
  s.ambient = ambient(l);
  s.exposure = 1.0;
  if (config.auto_exposure) {  // meter a grey horizontal surface against the reference daylight
    const SunAndSky ref = sunAndSky(DaylightParams{});
    const float e_ref = luminance(ref.sun_h + ambient(ref)), e = luminance(l.sun_h + s.ambient);
    s.exposure = std::clamp(static_cast<double>(e_ref / std::max(e, 1e-4f)), 0.25, 4.0);
  }
  return s;
}

SunDefaults sampleDaylight(const SkyConfig& config, uint64_t seed) {
  Rng rng(seed ^ 0x5u);  // the generator's historical sun stream: elevation, then azimuth
  if (!config.randomize) {
    SunDefaults s;
    s.elevation_deg = rng.uniform(35, 60);
    s.azimuth_deg = rng.uniform(0, 360);
    return s;
  }
  DaylightParams p;
  p.elevation_deg = rng.uniform(config.elevation_min_deg, config.elevation_max_deg);
  p.azimuth_deg = rng.uniform(0, 360);
  p.turbidity = rng.uniform(config.turbidity_min, config.turbidity_max);
  p.sun_intensity = rng.uniform(config.sun_intensity_min, config.sun_intensity_max);
  const bool cloudy = rng.chance(config.cloud_probability);
  const double cover = rng.uniform(config.cloud_cover_min, config.cloud_cover_max);
  p.cloud_cover = cloudy ? cover : 0.0;
  p.cloud_seed = rng.next();
  return makeDaylight(p, config);
}

}  // namespace riw::synth
