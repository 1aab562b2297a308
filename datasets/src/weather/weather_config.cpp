#include <riw/datasets/weather/weather_config.hpp>

#include <riw/core/error.hpp>

#include <algorithm>
#include <sstream>

namespace riw::weather {

namespace {
const std::vector<std::pair<Weather, std::string>>& names() {
  static const std::vector<std::pair<Weather, std::string>> kNames = {
      {Weather::kClear, "clear"},   {Weather::kFog, "fog"},         {Weather::kRain, "rain"},
      {Weather::kSunset, "sunset"}, {Weather::kMorning, "morning"}, {Weather::kOvercast, "overcast"}};
  return kNames;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

void readRgb(ConfigReader& r, const std::string& key, Rgb& rgb, double hi) {
  r.get(key, rgb);  // yaml-cpp rejects anything but 3 numbers (error names file:line)
  for (double x : rgb)
    if (!(x >= 0.0 && x <= hi))
      throw Error("config: every value of '" + key + "' must be in [0, " + std::to_string(hi) + "]");
}

void readLight(ConfigReader r, LightingPreset& l) {
  r.get("sun_elevation_deg", l.sun_elevation_deg, -10.0, 90.0);
  r.get("sun_azimuth_deg", l.sun_azimuth_deg, -360.0, 360.0);
  readRgb(r, "sun_colour", l.sun_colour, 10.0);
  readRgb(r, "ambient", l.ambient, 10.0);
  readRgb(r, "sky_zenith", l.sky_zenith, 10.0);
  readRgb(r, "sky_horizon", l.sky_horizon, 10.0);
  r.get("shadows", l.shadows);
  r.get("exposure", l.exposure, 0.01, 100.0);
}

void readGrade(ConfigReader r, ColourGrade& g) {
  r.get("exposure", g.exposure, 0.0, 100.0);
  readRgb(r, "tint", g.tint, 10.0);
  r.get("contrast", g.contrast, 0.0, 4.0);
  r.get("saturation", g.saturation, 0.0, 4.0);
}
}  // namespace

std::string weatherName(Weather w) {
  for (const auto& [k, n] : names())
    if (k == w) return n;
  return "clear";
}

Weather parseWeather(const std::string& name) {
  const std::string n = trim(name);
  std::string expected;
  for (const auto& [k, s] : names()) {
    if (s == n) return k;
    expected += (expected.empty() ? "" : ", ") + s;
  }
  throw Error("unknown weather '" + n + "' (expected one of " + expected + ")");
}

std::vector<Weather> parseWeatherList(const std::string& list) {
  std::vector<Weather> out;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (trim(item).empty()) {
      if (list.find_first_not_of(" \t,") == std::string::npos) continue;
      throw Error("empty weather name in '" + list + "'");
    }
    const Weather w = parseWeather(item);
    if (std::find(out.begin(), out.end(), w) == out.end()) out.push_back(w);
  }
  return out;
}

std::vector<Weather> allWeathers() {
  std::vector<Weather> all;
  for (const auto& [k, n] : names()) all.push_back(k);
  return all;
}

std::string imageFolder(Weather w, int camera) {
  const std::string base = "image_" + std::to_string(camera);
  return w == Weather::kClear ? base : base + "_" + weatherName(w);
}

LightingPreset RainConfig::lightDefaults() {
  LightingPreset l;  // sun behind the clouds: a weak direct term, grey diffuse sky light
  l.sun_elevation_deg = 55.0;
  l.sun_colour = {0.08, 0.08, 0.08};
  l.ambient = {0.42, 0.44, 0.47};
  l.sky_zenith = {0.40, 0.42, 0.45};
  l.sky_horizon = {0.52, 0.54, 0.56};
  l.shadows = false;
  return l;
}

IlluminationConfig IlluminationConfig::sunsetDefaults() {
  IlluminationConfig c;  // warm, low western sun, long shadows, orange horizon
  c.light.sun_elevation_deg = 5.0;
  c.light.sun_azimuth_deg = 250.0;
  c.light.sun_colour = {1.30, 0.62, 0.28};
  c.light.ambient = {0.20, 0.17, 0.22};
  c.light.sky_zenith = {0.16, 0.17, 0.38};
  c.light.sky_horizon = {1.00, 0.52, 0.22};
  c.light.shadows = true;
  c.light.exposure = 1.0;
  c.grade.tint = {1.06, 0.98, 0.90};
  c.grade.saturation = 1.1;
  return c;
}

IlluminationConfig IlluminationConfig::morningDefaults() {
  IlluminationConfig c;  // cool, low eastern sun, long shadows, pale blue sky
  c.light.sun_elevation_deg = 9.0;
  c.light.sun_azimuth_deg = 80.0;
  c.light.sun_colour = {0.85, 0.90, 1.05};
  c.light.ambient = {0.20, 0.25, 0.34};
  c.light.sky_zenith = {0.30, 0.45, 0.78};
  c.light.sky_horizon = {0.78, 0.80, 0.86};
  c.light.shadows = true;
  c.light.exposure = 1.05;
  c.grade.tint = {0.93, 0.98, 1.08};
  c.grade.saturation = 0.9;
  return c;
}

LightingPreset OvercastConfig::lightDefaults() {
  LightingPreset l;  // ambient only: no sun, no shadows, uniform grey sky
  l.sun_colour = {0.0, 0.0, 0.0};
  l.ambient = {0.62, 0.64, 0.67};
  l.sky_zenith = {0.66, 0.67, 0.69};
  l.sky_horizon = {0.74, 0.75, 0.76};
  l.shadows = false;
  return l;
}

ColourGrade OvercastConfig::gradeDefaults() {
  ColourGrade g;
  g.contrast = 0.7;
  g.saturation = 0.5;
  g.tint = {0.98, 1.0, 1.03};
  return g;
}

WeatherConfig readWeatherConfig(ConfigReader reader) {
  WeatherConfig c;
  reader.get("rerender", c.rerender);
  {
    ConfigReader r = reader.section("fog");
    r.get("beta", c.fog.beta, 0.0, 10.0);
    readRgb(r, "airlight", c.fog.airlight, 10.0);
  }
  {
    ConfigReader r = reader.section("rain");
    RainConfig& k = c.rain;
    readLight(r.section("light"), k.light);
    r.get("darken", k.darken, 0.0, 2.0);
    r.get("blur_sigma", k.blur_sigma, 0.0, 10.0);
    r.get("streak_density", k.streak_density, 0.0, 1e5);
    r.get("streak_angle_deg", k.streak_angle_deg, -80.0, 80.0);
    r.get("streak_angle_jitter_deg", k.streak_angle_jitter_deg, 0.0, 45.0);
    r.get("streak_length_min", k.streak_length_min, 1.0, 500.0);
    r.get("streak_length_max", k.streak_length_max, k.streak_length_min, 500.0);
    r.get("streak_opacity_min", k.streak_opacity_min, 0.0, 1.0);
    r.get("streak_opacity_max", k.streak_opacity_max, k.streak_opacity_min, 1.0);
    readRgb(r, "streak_radiance", k.streak_radiance, 10.0);
    r.get("wet_albedo", k.wet_albedo, 0.0, 1.0);
    r.get("wet_specular", k.wet_specular, 0.0, 10.0);
    r.get("puddle_scale", k.puddle_scale, 0.01, 1000.0);
    r.get("puddle_fraction", k.puddle_fraction, 0.0, 1.0);
    readRgb(r, "reflected_sky", k.reflected_sky, 10.0);
    r.get("drops", k.drops, 0, 1000);
    r.get("drop_radius_min", k.drop_radius_min, 1.0, 200.0);
    r.get("drop_radius_max", k.drop_radius_max, k.drop_radius_min, 200.0);
  }
  for (auto [key, ill] : {std::pair<const char*, IlluminationConfig*>{"sunset", &c.sunset}, {"morning", &c.morning}}) {
    ConfigReader r = reader.section(key);
    readLight(r.section("light"), ill->light);
    readGrade(r.section("grade"), ill->grade);
  }
  {
    ConfigReader r = reader.section("overcast");
    readLight(r.section("light"), c.overcast.light);
    readGrade(r.section("grade"), c.overcast.grade);
  }
  {
    ConfigReader r = reader.section("lidar");
    LidarWeatherConfig& l = c.lidar;
    r.get("fog_alpha", l.fog_alpha, 0.0, 10.0);
    r.get("rain_alpha", l.rain_alpha, 0.0, 10.0);
    r.get("max_range", l.max_range, 1.0, 10000.0);
    r.get("min_reflectance", l.min_reflectance, 1e-6, 1.0);
    r.get("fog_spurious_prob", l.fog_spurious_prob, 0.0, 1.0);
    r.get("rain_spurious_prob", l.rain_spurious_prob, 0.0, 1.0);
    r.get("spurious_range_min", l.spurious_range_min, 0.01, 1000.0);
    r.get("spurious_range_max", l.spurious_range_max, l.spurious_range_min, 1000.0);
    r.get("spurious_reflectance", l.spurious_reflectance, 0.0, 1.0);
  }
  return c;
}

}  // namespace riw::weather
