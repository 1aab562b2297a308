#include <riw/datasets/weather/synth_weather.hpp>

#include <algorithm>
#include <cmath>

#include "weather_rng.hpp"

namespace riw::weather {

namespace {
Eigen::Vector3f toVec(const Rgb& c) {
  return Eigen::Vector3f(static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2]));
}
Rgb toRgb(const Eigen::Vector3f& c) { return {c.x(), c.y(), c.z()}; }

uint64_t variantSeed(uint64_t scene_seed, size_t frame, Weather w) {
  return detail::splitmix64(detail::splitmix64(scene_seed ^ 0x3EA7ull) + frame * 0x100ull + static_cast<uint64_t>(w));
}
}  // namespace

synth::Lighting toSynthLighting(const LightingPreset& p) {
  synth::Lighting l = synth::Lighting::fromSun(p.sun_elevation_deg, p.sun_azimuth_deg);
  l.sun_color = toVec(p.sun_colour);
  l.ambient = toVec(p.ambient);
  l.sky_zenith = toVec(p.sky_zenith);
  l.sky_horizon = toVec(p.sky_horizon);
  l.shadows = p.shadows;
  l.road_wetness = 0.0f;  // the wet road is applyRain's (one model, not two)
  l.exposure = 1.0f;
  return l;
}

LightingPreset clearPreset(const synth::Scene& scene) {
  LightingPreset p;  // the scene's daylight (its clouds and haze only shape the sky)
  const synth::SunDefaults& d = scene.sun;
  p.sun_elevation_deg = d.elevation_deg;
  p.sun_azimuth_deg = d.azimuth_deg;
  p.sun_colour = toRgb(d.sun_color);
  p.ambient = toRgb(d.ambient);
  p.sky_zenith = toRgb(d.sky_zenith);
  p.sky_horizon = toRgb(d.sky_horizon);
  p.exposure = d.exposure;
  return p;
}

WeatherInput weatherInput(const synth::CameraFrame& frame, const synth::Scene& scene, int camera) {
  WeatherInput in;
  in.linear_rgb = frame.linear_rgb;
  in.range = frame.range;
  in.normal = frame.normal;
  in.sun_visible = frame.sun_visible;
  in.T_world_cam = frame.T_world_cam;
  const int w = frame.linear_rgb.cols, h = frame.linear_rgb.rows;
  in.camera = scene.calib.camera(camera, w, h);
  if (w != scene.image_width || h != scene.image_height) {  // reduced resolution, as the renderer
    const double sx = static_cast<double>(w) / scene.image_width, sy = static_cast<double>(h) / scene.image_height;
    in.camera.fx *= sx;
    in.camera.cx = (in.camera.cx + 0.5) * sx - 0.5;
    in.camera.fy *= sy;
    in.camera.cy = (in.camera.cy + 0.5) * sy - 0.5;
  }
  if (!frame.material.empty()) {
    std::vector<uint8_t> is_road(65536, 0);
    for (size_t m = 0; m < scene.materials.size() && m < is_road.size(); ++m)
      is_road[m] = scene.materials[m].is_road ? 255 : 0;
    in.road_mask = cv::Mat(frame.material.size(), CV_8U);
    for (int y = 0; y < frame.material.rows; ++y) {
      const uint16_t* m = frame.material.ptr<uint16_t>(y);
      uint8_t* r = in.road_mask.ptr<uint8_t>(y);
      for (int x = 0; x < frame.material.cols; ++x) r[x] = is_road[m[x]];
    }
  }
  return in;
}

cv::Mat renderWeatherVariant(synth::SceneRenderer& renderer, size_t frame, Weather weather,
                             const synth::CameraFrame& clear, const WeatherConfig& config,
                             const synth::CameraRenderOptions& options) {
  const synth::Scene& scene = renderer.scene();
  const uint64_t seed = variantSeed(scene.seed ^ options.noise_seed, frame, weather);
  WeatherInput in = weatherInput(clear, scene, options.camera);
  double exposure = 1.0;
  if (weather != Weather::kClear && weather != Weather::kFog) {
    const LightingPreset preset = lightingPreset(weather, config, LightingPreset{});
    if (config.rerender) {
      synth::CameraRenderOptions relit = options;
      relit.compute_normals = false;  // geometry (range, normals, materials) comes from `clear`
      relit.make_bgr = false;         // only the radiance is used
      synth::Lighting light = toSynthLighting(preset);
      if (weather == Weather::kSunset || weather == Weather::kMorning) {  // the scene's clouds, new sun
        light.turbidity = static_cast<float>(scene.sun.turbidity);
        light.cloud_cover = static_cast<float>(scene.sun.cloud_cover);
        light.cloud_seed = scene.sun.cloud_seed;
      }
      in.linear_rgb = renderer.renderCamera(frame, light, relit).linear_rgb;
    } else {
      // The clear render's radiance includes its metering exposure: take it out (in a new
      // image: in.linear_rgb shares the clear render's pixels).
      cv::Mat relit = relightApproximate(in, clearPreset(scene), preset);
      if (clear.exposure != 1.0f) relit *= 1.0 / std::max(clear.exposure, 1e-6f);
      in.linear_rgb = relit;
    }
    exposure = preset.exposure;
  }
  cv::Mat out = applyWeather(weather, in, config, seed);
  if (exposure != 1.0) out *= exposure;
  return synth::cameraImage(out, scene.camera_effects, frame, seed, options.noise);
}

void degradeLidarScan(synth::LidarScan& scan, Weather weather, const LidarWeatherConfig& config, uint64_t seed,
                      LidarWeatherStats* stats) {
  std::vector<size_t> source;
  PointCloud cloud = applyLidarWeather(scan.cloud, weather, config, seed, stats, &source);
  synth::LidarScan out;
  const auto pick = [&](const auto& v, size_t i, auto fallback) { return i < v.size() ? v[i] : fallback; };
  for (size_t k = 0; k < source.size(); ++k) {
    const bool spurious = (source[k] & kSpuriousBit) != 0;
    const size_t i = source[k] & ~kSpuriousBit;
    out.ring.push_back(pick(scan.ring, i, uint16_t{0}));
    out.column.push_back(pick(scan.column, i, uint16_t{0}));
    const float r = cloud.xyz[k].norm();
    out.range.push_back(spurious ? r : pick(scan.range, i, r));
    out.true_range.push_back(spurious ? r : pick(scan.true_range, i, r));
    out.incidence_cos.push_back(spurious ? 1.0f : pick(scan.incidence_cos, i, 1.0f));
    out.material.push_back(spurious ? synth::CameraFrame::kNoMaterial : pick(scan.material, i, synth::CameraFrame::kNoMaterial));
  }
  out.cloud = std::move(cloud);
  scan = std::move(out);
}

synth::WeatherHooks makeWeatherHooks(const WeatherConfig& config, const synth::CameraRenderOptions& camera) {
  synth::WeatherHooks hooks;
  hooks.render_variant = [config, camera](const std::string& name, synth::SceneRenderer& renderer, size_t frame,
                                          const synth::CameraFrame& clear) {
    return renderWeatherVariant(renderer, frame, parseWeather(name), clear, config, camera);
  };
  hooks.degrade_lidar = [config](const std::string& name, synth::LidarScan& scan, uint64_t seed) {
    degradeLidarScan(scan, parseWeather(name), config.lidar, seed);
  };
  return hooks;
}

}  // namespace riw::weather
