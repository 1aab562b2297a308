#pragma once
// Weather variants of the synthetic world: the list of variants and one config struct per
// effect, with defaults, loadable from YAML through riw::ConfigReader.
//
// All colours are LINEAR RGB radiance/irradiance (the renderer's CameraFrame::linear_rgb
// space, ~[0, 1]); the 8-bit image is made afterwards by synth::toSensorImage.
#include <riw/core/config.hpp>

#include <array>
#include <string>
#include <vector>

namespace riw::weather {

/// The appearance variants of one frame (Virtual KITTI 2 style: same geometry and motion).
enum class Weather { kClear, kFog, kRain, kSunset, kMorning, kOvercast };

/// "clear", "fog", "rain", "sunset", "morning", "overcast".
std::string weatherName(Weather w);
/// Inverse of weatherName; throws riw::Error "unknown weather 'x' (expected ...)".
Weather parseWeather(const std::string& name);
/// Comma-separated list ("fog,rain"); empty string -> empty list; duplicates removed.
std::vector<Weather> parseWeatherList(const std::string& list);
/// Every variant, clear first.
std::vector<Weather> allWeathers();
/// The image folder of a variant: "image_2" for clear, "image_2_<name>" otherwise.
std::string imageFolder(Weather w, int camera = 2);

using Rgb = std::array<double, 3>;

/// The light a variant is re-rendered with (maps onto synth::Lighting).
struct LightingPreset {
  double sun_elevation_deg = 50.0;     // above the horizon; low sun -> long cast shadows
  double sun_azimuth_deg = 135.0;      // world frame, from +x towards +y
  Rgb sun_colour{1.00, 0.97, 0.90};    // linear RGB irradiance of the sun (0 = no sun)
  Rgb ambient{0.30, 0.33, 0.38};       // linear RGB sky irradiance
  Rgb sky_zenith{0.25, 0.45, 0.85};    // sky radiance overhead
  Rgb sky_horizon{0.70, 0.80, 0.92};   // sky radiance at the horizon
  bool shadows = true;
  double exposure = 1.0;
};

/// A colour grade on linear RGB (applyColourGrade): c' = m + contrast*(L(c'') - m) + sat*(c'' - L(c''))
/// with c'' = exposure * tint * c, L the Rec.709 luminance and m the mean luminance of the image.
struct ColourGrade {
  double exposure = 1.0;
  Rgb tint{1.0, 1.0, 1.0};
  double contrast = 1.0;               // about the mean luminance (1 = unchanged)
  double saturation = 1.0;             // 0 = grey, 1 = unchanged
};

/// Fog by atmospheric scattering (Koschmieder): I = J*t + A*(1-t), t = exp(-beta*d).
struct FogConfig {
  double beta = 0.02;                  // extinction (1/m); visibility ln(20)/beta ~ 150 m
  Rgb airlight{0.78, 0.80, 0.83};      // A, the fog radiance at infinite distance (sky)
};

/// Rain: darker, slightly blurred image, slanted streaks, wet road, optional lens drops.
struct RainConfig {
  LightingPreset light = lightDefaults();
  double darken = 0.75;                // scale of the scene radiance (rainy light, wet air)
  double blur_sigma = 0.8;             // px, Gaussian blur of the scene (wet air / optics)
  double streak_density = 1500.0;      // streaks per megapixel
  double streak_angle_deg = 12.0;      // mean slant from vertical (wind), towards +u
  double streak_angle_jitter_deg = 3.0;
  double streak_length_min = 10.0;     // px (far drops)
  double streak_length_max = 45.0;     // px (near drops)
  double streak_opacity_min = 0.10;    // streak opacity range (alpha towards streak radiance)
  double streak_opacity_max = 0.35;
  Rgb streak_radiance{0.80, 0.82, 0.85};
  double wet_albedo = 0.6;             // wet / dry road albedo (water darkens asphalt)
  double wet_specular = 1.0;           // weight of the Fresnel sky reflection on the road
  double puddle_scale = 3.0;           // m, size of the puddle pattern on the road
  double puddle_fraction = 0.35;       // share of the road covered by puddles
  Rgb reflected_sky{0.38, 0.40, 0.43}; // radiance the wet road mirrors (overcast sky)
  int drops = 0;                       // lens drops (0 = none)
  double drop_radius_min = 6.0;        // px
  double drop_radius_max = 18.0;       // px

  static LightingPreset lightDefaults();
};

/// Low sun (sunset, morning): re-rendered with `light` (long shadows come from the renderer's
/// shadow rays), then `grade` adds the atmosphere's tint.
struct IlluminationConfig {
  LightingPreset light;
  ColourGrade grade;

  static IlluminationConfig sunsetDefaults();
  static IlluminationConfig morningDefaults();
};

/// Overcast: re-rendered with ambient light only (no sun, no shadows), then graded to low
/// contrast and saturation.
struct OvercastConfig {
  LightingPreset light = lightDefaults();
  ColourGrade grade = gradeDefaults();

  static LightingPreset lightDefaults();
  static ColourGrade gradeDefaults();
};

/// LiDAR degradation in fog and rain (used only with --lidar-weather). Returned power of a
/// hard target of reflectance rho at range R: P = rho * exp(-2*alpha*R) / R^2; a return is
/// detected when P >= P_min = min_reflectance / max_range^2 (the weakest clear-weather return
/// the sensor still sees; reflectances are floored at min_reflectance, so nothing is lost in
/// clear air). Scattering near the sensor adds spurious echoes; the sensor reports the
/// strongest echo of each beam (the HDL-64E strongest-return mode used by KITTI).
struct LidarWeatherConfig {
  double fog_alpha = 0.02;             // 1/m; same extinction as the camera fog by default
  double rain_alpha = 0.003;           // 1/m; ~25 mm/h rain (0.365 * R^0.63 per km)
  double max_range = 120.0;            // m
  double min_reflectance = 0.1;
  double fog_spurious_prob = 0.02;     // per beam, probability of a fog echo
  double rain_spurious_prob = 0.005;   // per beam, probability of a raindrop echo
  double spurious_range_min = 0.8;     // m, spurious echoes are uniform in [min, max]
  double spurious_range_max = 6.0;
  double spurious_reflectance = 0.05;  // scattering reflectance of the echo; also the
                                       // reflectance written for a spurious point (label 0)
};

/// All weather effects.
struct WeatherConfig {
  /// Rain, sunset, morning, overcast: true -> re-render with the variant's light (cast
  /// shadows from the new sun, exact shading); false -> relightApproximate on the clear render
  /// (about 4x faster, no new cast shadows). A re-render costs about one clear render (~65 ms
  /// on 2 idle cores), which keeps each variant within the 0.1 s/frame budget.
  bool rerender = true;
  FogConfig fog;
  RainConfig rain;
  IlluminationConfig sunset = IlluminationConfig::sunsetDefaults();
  IlluminationConfig morning = IlluminationConfig::morningDefaults();
  OvercastConfig overcast;
  LidarWeatherConfig lidar;
};

/// Reads the sections fog, rain, sunset, morning, overcast, lidar of `reader` (each optional;
/// lighting under "<variant>.light", grades under "<variant>.grade") over the defaults, with
/// range checks. Call finish() on the root reader afterwards to reject unknown keys.
WeatherConfig readWeatherConfig(ConfigReader reader);

}  // namespace riw::weather
