// LiDAR in fog and rain: two-way extinction exp(-2*alpha*R) of the returned power, loss below
// the detection threshold, and near-range scattering echoes (strongest-return reporting).
// The power model is the hard-target LiDAR equation P ~ rho * exp(-2*alpha*R) / R^2 used by
// Rasshofer et al. (2011) and Hahner et al., "Fog Simulation on Real LiDAR Point Clouds" (2021).
#include <riw/datasets/weather/lidar_weather.hpp>

#include <riw/core/error.hpp>

#include <algorithm>
#include <cmath>

#include "weather_rng.hpp"

namespace riw::weather {

namespace {

/// Principal branch of Lambert's W for x >= 0 (w * e^w = x), Halley iterations.
double lambertW0(double x) {
  double w = x < 1.0 ? x * (1.0 - x) : std::log(x) - std::log(std::log(x) + 1.0) + 0.5;
  if (x < 1.0) w = std::max(w, 0.5 * x);
  for (int i = 0; i < 50; ++i) {
    const double e = std::exp(w);
    const double f = w * e - x;
    const double step = f / (e * (w + 1.0) - (w + 2.0) * f / (2.0 * w + 2.0));
    w -= step;
    if (std::abs(step) <= 1e-15 * (1.0 + std::abs(w))) break;
  }
  return w;
}

double thresholdPower(const LidarWeatherConfig& c) { return c.min_reflectance / (c.max_range * c.max_range); }

}  // namespace

double lidarReturnPower(double reflectance, double range, double alpha) {
  return reflectance * std::exp(-2.0 * alpha * range) / (range * range);
}

double lidarDetectionRange(double reflectance, double alpha, const LidarWeatherConfig& c) {
  const double ratio = std::sqrt(std::max(reflectance, c.min_reflectance) / c.min_reflectance);
  if (alpha <= 0.0) return c.max_range * ratio;
  return lambertW0(alpha * c.max_range * ratio) / alpha;
}

double lidarAlpha(Weather weather, const LidarWeatherConfig& c) {
  if (weather == Weather::kFog) return c.fog_alpha;
  if (weather == Weather::kRain) return c.rain_alpha;
  return 0.0;
}

PointCloud applyLidarWeather(const PointCloud& scan, Weather weather, const LidarWeatherConfig& c, uint64_t seed,
                             LidarWeatherStats* stats, std::vector<size_t>* source) {
  LidarWeatherStats st;
  st.input = scan.size();
  if (source) source->clear();
  if (weather != Weather::kFog && weather != Weather::kRain) {
    st.output = scan.size();
    if (stats) *stats = st;
    if (source)
      for (size_t i = 0; i < scan.size(); ++i) source->push_back(i);
    return scan;
  }
  const double alpha = lidarAlpha(weather, c);
  const double p_spurious = weather == Weather::kFog ? c.fog_spurious_prob : c.rain_spurious_prob;
  const double p_min = thresholdPower(c);
  const bool labels = scan.hasLabels();
  const bool dynamic = !scan.dynamic.empty() && scan.dynamic.size() == scan.size();
  PointCloud out;
  out.reserve(scan.size());
  detail::Rng rng(seed, 0x11DA4ull);
  for (size_t i = 0; i < scan.size(); ++i) {
    const Eigen::Vector3f& p = scan.xyz[i];
    const double range = p.cast<double>().norm();
    if (!std::isfinite(range)) throw Error("lidar weather: point " + std::to_string(i) + " is not finite");
    // Two draws per beam whatever happens, so each beam's randomness does not depend on others.
    const double u_echo = rng.uniform(), u_range = rng.uniform();
    const float reflectance = i < scan.intensity.size() ? scan.intensity[i] : 0.f;
    const double hard = range > 0 ? lidarReturnPower(std::max<double>(reflectance, c.min_reflectance), range, alpha) : 0;
    const bool detected = range > 0 && hard >= p_min;
    bool echo = false;
    double echo_range = 0;
    if (u_echo < p_spurious && range > 0) {
      echo_range = c.spurious_range_min + (c.spurious_range_max - c.spurious_range_min) * u_range;
      const double soft = lidarReturnPower(c.spurious_reflectance, echo_range, alpha);
      echo = soft >= p_min && (!detected || soft > hard);
    }
    if (echo) {
      out.xyz.push_back((p.cast<double>() * (echo_range / range)).cast<float>());
      out.intensity.push_back(static_cast<float>(c.spurious_reflectance));
      if (labels) out.label.push_back(0u);
      if (dynamic) out.dynamic.push_back(0);
      ++st.spurious;
      if (!detected) ++st.lost;
      if (source) source->push_back(i | kSpuriousBit);
    } else if (detected) {
      out.xyz.push_back(p);
      out.intensity.push_back(static_cast<float>(reflectance * std::exp(-2.0 * alpha * range)));
      if (labels) out.label.push_back(scan.label[i]);
      if (dynamic) out.dynamic.push_back(scan.dynamic[i]);
      if (source) source->push_back(i);
    } else {
      ++st.lost;
    }
  }
  st.output = out.size();
  if (stats) *stats = st;
  return out;
}

}  // namespace riw::weather
