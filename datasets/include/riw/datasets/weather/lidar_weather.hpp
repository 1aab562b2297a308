#pragma once
// LiDAR degradation in fog and rain (the --lidar-weather option; off by default): a pure,
// seeded function on a scan in the sensor frame. Model and parameters: LidarWeatherConfig.
#include <riw/core/point_cloud.hpp>
#include <riw/datasets/weather/weather_config.hpp>

#include <cstdint>
#include <vector>

namespace riw::weather {

/// Relative returned power of a hard target: rho * exp(-2*alpha*R) / R^2 (R > 0).
double lidarReturnPower(double reflectance, double range, double alpha);
/// Largest range at which a target of `reflectance` is still detected in extinction alpha:
/// the root of P(R) = P_min, R* = W(alpha * max_range * sqrt(rho / min_reflectance)) / alpha
/// (W = Lambert's W; alpha = 0 -> max_range * sqrt(rho / min_reflectance)); rho floored at
/// min_reflectance.
double lidarDetectionRange(double reflectance, double alpha, const LidarWeatherConfig& config);
/// The extinction of a variant (fog_alpha, rain_alpha, 0 for the others).
double lidarAlpha(Weather weather, const LidarWeatherConfig& config);

/// What applyLidarWeather did.
struct LidarWeatherStats {
  size_t input = 0, lost = 0, spurious = 0, output = 0;
};

/// Degrades a scan (sensor at the origin): every point is attenuated (intensity *=
/// exp(-2*alpha*R)) and dropped when its power falls below P_min; with probability
/// spurious_prob a beam also gets a scattering echo at a uniform range in [spurious_range_min,
/// spurious_range_max] along the same direction, reported instead of the hard target when it
/// is stronger (or the target was lost). Spurious points get label 0 (unlabelled), dynamic 0
/// and reflectance config.spurious_reflectance. Ring order is kept (echoes replace their beam's
/// point in place). Clear/illumination variants return the scan unchanged. `source`, when
/// given, receives for every output point the index of its input point (its beam), with
/// kSpuriousBit set for spurious echoes.
constexpr size_t kSpuriousBit = size_t{1} << (sizeof(size_t) * 8 - 1);
PointCloud applyLidarWeather(const PointCloud& scan, Weather weather, const LidarWeatherConfig& config, uint64_t seed,
                             LidarWeatherStats* stats = nullptr, std::vector<size_t>* source = nullptr);

}  // namespace riw::weather
