#pragma once
// Glue between the weather effects and the synthetic renderer: lighting presets as
// synth::Lighting, a CameraFrame as WeatherInput, and the synth::WeatherHooks that
// synth::writeSequence calls for every extra variant (riwslam synth and synth-dataset).
//
// How each variant is made (all keep geometry, motion and ground truth):
//   fog       the clear render's linear radiance + range -> applyFog (no re-render)
//   rain      re-render with RainConfig::light (weak sun, grey sky) -> applyRain (wet road,
//             streaks, blur; uses the clear render's range, road materials and normals)
//   sunset    re-render with the low warm sun (renderer shadow rays: long shadows) -> grade
//   morning   re-render with the low cool sun (long shadows) -> grade
//   overcast  re-render with ambient light only, no shadows -> low contrast/saturation grade
// then exposure and the scene's camera, synth::cameraImage (camera effects: exposure drift,
// blur, vignetting, noise, white balance, tone curve; toSensorImage when disabled). With
// WeatherConfig::rerender = false the re-renders are replaced by relightApproximate (no new
// cast shadows).
#include <riw/datasets/synth/renderer.hpp>
#include <riw/datasets/synth/sequence_writer.hpp>
#include <riw/datasets/weather/camera_weather.hpp>
#include <riw/datasets/weather/lidar_weather.hpp>

namespace riw::weather {

/// The renderer's light for a preset (sun from elevation/azimuth, colours, shadows;
/// exposure is applied by renderWeatherVariant, so Lighting::exposure stays 1).
synth::Lighting toSynthLighting(const LightingPreset& preset);

/// The scene's clear-weather light (what writeSequence renders image_2 with): Scene::sun's
/// direction, colours and metering exposure (its clouds and turbidity only shape the sky).
LightingPreset clearPreset(const synth::Scene& scene);

/// The buffers of a render: linear_rgb, range, normals, T_world_cam from `frame`, road mask
/// from the materials flagged is_road, intrinsics of camera `camera` of the scene.
WeatherInput weatherInput(const synth::CameraFrame& frame, const synth::Scene& scene, int camera);

/// The 8-bit BGR image of variant `weather` of frame `frame`; `clear` is that frame's
/// clear-weather render (renderer already at the frame time). Seeded by the scene seed, the
/// frame and the variant.
cv::Mat renderWeatherVariant(synth::SceneRenderer& renderer, size_t frame, Weather weather,
                             const synth::CameraFrame& clear, const WeatherConfig& config,
                             const synth::CameraRenderOptions& options);

/// applyLidarWeather on a LidarScan in place, keeping its per-point arrays consistent
/// (spurious echoes: their beam's ring/column, range = true_range = echo range, incidence 1,
/// material CameraFrame::kNoMaterial).
void degradeLidarScan(synth::LidarScan& scan, Weather weather, const LidarWeatherConfig& config, uint64_t seed,
                      LidarWeatherStats* stats = nullptr);

/// Hooks for synth::writeSequence built from this config and image_2's render options.
synth::WeatherHooks makeWeatherHooks(const WeatherConfig& config, const synth::CameraRenderOptions& camera);

}  // namespace riw::weather
