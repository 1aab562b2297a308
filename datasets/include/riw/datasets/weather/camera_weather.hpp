#pragma once
// Camera weather effects: pure, seeded functions on a linear RGB image plus the per-pixel
// buffers of its render (distance, road mask, normals). Each returns a new image of the same
// size; the inputs are never modified. Same inputs and seed -> the same output.
#include <riw/core/camera.hpp>
#include <riw/core/se3.hpp>
#include <riw/datasets/weather/weather_config.hpp>

#include <opencv2/core.hpp>
#include <cstdint>

namespace riw::weather {

/// One rendered view and the buffers the effects need.
struct WeatherInput {
  cv::Mat linear_rgb;  // CV_32FC3 linear RGB radiance (R, G, B channel order)
  cv::Mat range;       // CV_32F distance from the camera centre (m); +inf (or NaN) = sky
  cv::Mat road_mask;   // CV_8U, nonzero on wettable road; empty -> no wet road
  cv::Mat normal;      // CV_32FC3 unit world-frame normals; empty -> road normal = world up
  cv::Mat sun_visible; // CV_8U 255 where the render's sun lit the pixel (relightApproximate)
  PinholeCamera camera;  // intrinsics of the view (rain: view rays for Fresnel and puddles)
  SE3 T_world_cam;       // pose of the view (world frame z up)
};

/// Fog transmission t = exp(-beta * d) (Koschmieder's law); d = +inf or NaN -> 0, d <= 0 -> 1.
double fogTransmission(double distance, double beta);

/// Fog: I = J*t + A*(1-t) per pixel, t = fogTransmission(range, beta), A = config.airlight.
/// Needs linear_rgb and range only.
cv::Mat applyFog(const WeatherInput& in, const FogConfig& config);

/// What applyRain drew, for tests and debugging.
struct RainLayers {
  cv::Mat streak_alpha;  // CV_32F opacity of the rain streaks per pixel (0 = none)
  cv::Mat wetness;       // CV_32F road wetness (0 dry .. 1 puddle), 0 off the road
};

/// Rain: the scene is darkened (config.darken) and blurred (blur_sigma); the road gets a
/// wet appearance L' = L*lerp(1, wet_albedo, w) + w^2*wet_specular*F(cos)*reflected_sky with
/// Schlick's Fresnel F for water (F0 = 0.02), w the seeded puddle wetness; then slanted
/// streaks at random depths (occluded by nearer surfaces), of seeded length and opacity, are
/// composited, and optional lens drops. Geometry is untouched.
cv::Mat applyRain(const WeatherInput& in, const RainConfig& config, uint64_t seed, RainLayers* layers = nullptr);

/// Rec.709 luminance of a linear RGB pixel.
inline double luminance(const cv::Vec3f& rgb) { return 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]; }

/// Colour grade (see ColourGrade); sky pixels are graded like the rest.
cv::Mat applyColourGrade(const cv::Mat& linear_rgb, const ColourGrade& grade);

/// Schlick's Fresnel reflectance for a dielectric with normal-incidence reflectance f0.
inline double schlickFresnel(double cos_theta, double f0) {
  const double m = 1.0 - (cos_theta < 0 ? 0 : cos_theta > 1 ? 1 : cos_theta);
  return f0 + (1.0 - f0) * m * m * m * m * m;
}

/// Shading model of the synthetic renderer (datasets/src/synth/camera_render.cpp), which
/// relightApproximate inverts: irradiance E(n) = ambient * (0.55 + 0.45 n_z) + sun * max(0, n.l)
/// (the sun term only where the sun is visible), sky radiance = horizon + (zenith - horizon) *
/// sqrt(max(0, d_z)) for a view direction d.
cv::Vec3f shadingIrradiance(const LightingPreset& light, const Eigen::Vector3d& normal, bool sun_visible);
cv::Vec3f skyRadiance(const LightingPreset& light, const Eigen::Vector3d& view_dir);
/// Unit world-frame vector towards the sun of a preset.
Eigen::Vector3d sunDirection(const LightingPreset& light);

/// Relighting without a re-render (the fast path; `WeatherConfig::rerender = false`): per
/// pixel, albedo = L / E_from(n, sun_visible) and L' = albedo * E_to(n, true); sky pixels get
/// the new sky. APPROXIMATION: no cast shadows for the new sun (the old shadows are lifted),
/// specular highlights scale with the diffuse light. Needs linear_rgb, range, normal, camera
/// and T_world_cam; sun_visible optional (empty: lit wherever n.l > 0).
cv::Mat relightApproximate(const WeatherInput& in, const LightingPreset& from, const LightingPreset& to);

/// The post-render effect of a variant on a frame rendered with that variant's lighting
/// (lightingPreset): clear -> unchanged copy, fog -> applyFog, rain -> applyRain,
/// sunset/morning/overcast -> applyColourGrade with the variant's grade.
cv::Mat applyWeather(Weather weather, const WeatherInput& in, const WeatherConfig& config, uint64_t seed);

/// The light a variant is rendered with: clear and fog use `clear` (the scene's day light),
/// the others their preset from `config`.
LightingPreset lightingPreset(Weather weather, const WeatherConfig& config, const LightingPreset& clear);

}  // namespace riw::weather
