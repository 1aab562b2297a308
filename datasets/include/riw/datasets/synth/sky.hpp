#pragma once
// Daylight of the synthetic world: the sky the camera sees (a Perez / Preetham-shaped
// gradient, a glow round the sun, optional procedural clouds) and the per-scene random sun
// and sky (domain randomisation) with the direct / ambient light made consistent with them.
//
// References: Perez, Seals, Michalsky, "All-weather model for sky luminance distribution",
// Solar Energy 50(3), 1993 (the gradation and circumsolar terms); Preetham, Shirley, Smits,
// "A practical analytic model for daylight", SIGGRAPH 1999 (their coefficients as functions
// of turbidity T, and the zenith luminance); Kasten & Young, "Revised optical air mass tables
// and approximation formula", Applied Optics 28(22), 1989; Hansen & Travis 1974 (Rayleigh
// optical depth) with the Angstrom law for haze.
//
// All colours are linear RGB in the renderer's units (a white Lambertian surface facing a sun
// of colour c reflects c).
#include <riw/datasets/synth/scene.hpp>

#include <Eigen/Core>
#include <cstdint>

namespace riw {
class ConfigReader;
}

namespace riw::synth {

struct Lighting;

/// Per-scene daylight randomisation (YAML section "scene.sky"). Every scene draws its sun
/// elevation, azimuth, turbidity, sun intensity and clouds from these ranges and its seed.
struct SkyConfig {
  bool randomize = true;               // false: sun elevation in [35, 60] deg, fixed colours
                                       // (the renderer's historical light), no clouds
  double elevation_min_deg = 25.0;     // daylight: the sun well above the horizon
  double elevation_max_deg = 62.0;
  double turbidity_min = 2.0;          // Preetham's T: 2 very clear (deep blue) .. 6 hazy
  double turbidity_max = 4.0;
  double sun_intensity_min = 0.85;     // scales the direct sun (thin haze, season)
  double sun_intensity_max = 1.15;
  double cloud_probability = 0.5;      // share of scenes with clouds
  double cloud_cover_min = 0.15;       // share of the cloud layer covered, when cloudy
  double cloud_cover_max = 0.6;
  double diffuse_fraction = 0.2;       // share of the sky in the global horizontal irradiance
                                       // under the reference daylight, open sky (clear days:
                                       // 0.15-0.25); sets the sky's ambient light (see below)
  double sky_view_factor = 0.5;        // share of a surface's hemisphere that is open sky in
                                       // a street (the rest: facades, trees, ground)
  double surround_albedo = 0.2;        // reflectance of that rest (bounce light)
  bool auto_exposure = true;           // scale radiance so that a grey horizontal surface has
                                       // the reference daylight's brightness (camera metering)

  void read(ConfigReader section);
};

/// The reference daylight: sun at 50 deg, turbidity 2.5, no clouds. Its sun colour is the
/// renderer's default Lighting::sun_color, and auto exposure keeps other scenes at its level.
constexpr double kReferenceElevationDeg = 50.0;
constexpr double kReferenceTurbidity = 2.5;

/// Relative optical air mass towards a body at `elevation_deg` above the horizon
/// (Kasten & Young 1989): 1 / (sin h + 0.50572 (h + 6.07995)^-1.6364), h in degrees.
double relativeAirMass(double elevation_deg);

/// Direct-beam transmittance of the atmosphere in R, G, B (wavelengths 610, 550, 465 nm) for
/// the sun at `elevation_deg` and Preetham turbidity T: exp(-m (tau_R + tau_A)) with Rayleigh
/// tau_R = 0.008569 l^-4 (1 + 0.0113 l^-2 + 0.00013 l^-4) (l in um) and haze
/// tau_A = (T - 1) tau_R(550 nm) (l / 0.55)^-1.3 (T = (tau_R + tau_A) / tau_R at 550 nm).
Eigen::Vector3f atmosphericTransmittance(double elevation_deg, double turbidity);

/// Preetham's zenith luminance (kcd/m^2) for the sun at `elevation_deg` and turbidity T:
/// (4.0453 T - 4.9710) tan(chi) - 0.2155 T + 2.4192, chi = (4/9 - T/120)(pi - 2 theta_s).
double zenithLuminance(double elevation_deg, double turbidity);

/// Weight of the zenith colour at view direction `dir` (unit, world z up): Perez's gradation
/// term normalised to 1 at the zenith and 0 at the horizon, exp(B (1/cos(theta) - 1)) with
/// B = -0.3554 T + 0.4275; 0 for directions at or below the horizon.
float skyGradation(float dir_z, float turbidity);

/// Perez's circumsolar term C exp(D gamma) + E cos^2(gamma) (gamma: angle to the sun) with
/// Preetham's luminance coefficients C = -0.0227 T + 5.3251, D = 0.1206 T - 2.5771,
/// E = -0.0670 T + 0.3703.
float circumsolar(float cos_gamma, float turbidity);

/// Density 0..1 of the procedural cloud layer (4 octaves of value noise on a plane above the
/// camera, thresholded so that `Lighting::cloud_cover` of the layer is covered; fading into the
/// haze towards the horizon). 0 when cloud_cover is 0 or dir points below ~1 deg.
float cloudDensity(const Lighting& light, const Eigen::Vector3f& dir);

/// Sky radiance along unit world direction `dir` without the sun disc:
///   L = lerp(horizon, zenith, skyGradation) + 0.08 sun_color circumsolar(gamma), then mixed
///   with the cloud radiance (0.5 sun_color + 0.75 luminance(horizon), darker in thick parts)
///   by the cloud opacity.
Eigen::Vector3f diffuseSkyRadiance(const Lighting& light, const Eigen::Vector3f& dir);
/// What the camera sees where a ray escapes: diffuseSkyRadiance plus the sun disc and its
/// bloom, 3 sun_color cos(gamma)^800 (hidden by clouds).
Eigen::Vector3f skyRadiance(const Lighting& light, const Eigen::Vector3f& dir);

/// Cosine-weighted mean of diffuseSkyRadiance over the upper hemisphere (= sky irradiance on
/// a horizontal surface / pi, i.e. the renderer's "ambient" of a fully open sky); n x 2n
/// stratified directions.
Eigen::Vector3f skyIrradiance(const Lighting& light, int n = 24);

/// The parameters a scene's daylight is built from (sampleDaylight draws them).
struct DaylightParams {
  double elevation_deg = kReferenceElevationDeg;
  double azimuth_deg = 135.0;
  double turbidity = kReferenceTurbidity;
  double sun_intensity = 1.0;
  double cloud_cover = 0.0;
  uint64_t cloud_seed = 0;
};

/// The daylight of `p`, consistent in itself:
///   sun colour   = Lighting{}.sun_color * T(elevation, T) / T(50 deg, 2.5) * sun_intensity
///   sky colours  = zenith/horizon between a clear and a hazy palette by (T - 2) / 4, scaled
///                  by zenithLuminance(elevation, T) / zenithLuminance(50 deg, T)
///   ambient      = svf * D + (1 - svf) * rho * (sun * sin(elevation) + D), D = k * S with
///                  S = skyIrradiance and k = skyIrradianceScale (open sky and light bounced
///                  off the surroundings)
///   exposure     = luminance(E_ref) / luminance(E) with E = sun * sin(elevation) + ambient
///                  (when auto_exposure; else 1).
SunDefaults makeDaylight(const DaylightParams& p, const SkyConfig& config = {});

/// k: the rendered sky is brighter, relative to the sun, than a real one (its colours are those
/// a camera exposed for the road records); its irradiance S is scaled by k so that under the
/// reference daylight an open sky gives diffuse_fraction of the global horizontal irradiance:
/// lum(k S_ref) / lum(k S_ref + sun_ref sin(50 deg)) = diffuse_fraction.
float skyIrradianceScale(const SkyConfig& config);

/// Draws a scene's daylight from `config` and the scene seed (deterministic).
SunDefaults sampleDaylight(const SkyConfig& config, uint64_t seed);

}  // namespace riw::synth
