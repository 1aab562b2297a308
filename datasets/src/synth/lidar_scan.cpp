// HDL-64E-like LiDAR: 64 beams x azimuth_steps columns cast from the Velodyne origin at the
// frame time. What makes it a real sensor rather than a ray caster (LidarConfig):
//  - per-beam calibration, fixed for the sensor (calibration_seed): the true elevation of each
//    laser deviates from the nominal layout, each has a constant range offset and its own power
//    x gain (log-normal), which shows as ring-wise banding of the remission and of the dropouts;
//  - range noise growing with range, sigma(r) = range_noise_sigma + range_noise_per_m * r;
//  - returns from inside grass and foliage (Material::lidar_penetration), not their surface;
//  - lost returns: with the returned power P = rho cos(theta) g min(1, (10 m / r)^2) (the
//    hard-target LiDAR equation, normalised at 10 m), a return is detected with probability
//    1 / (1 + (P_threshold / P)^(1 / softness)): dark, grazing and far surfaces drop out; glossy
//    and glass surfaces mirror part of the pulse away (specular_loss * specular^2 * (1 - cos/2));
//    plus a random per-return loss;
//  - remission = rho (f + (1 - f) cos) g exp(-r / range_decay) with multiplicative and additive
//    noise, clamped to [0, 1] and quantised like KITTI's (multiples of 0.01).
// Every random draw is a hash of (seed, beam, column), so the scan does not depend on thread order.
#include <riw/core/config.hpp>
#include <riw/core/error.hpp>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "embree_scene.hpp"
#include "random.hpp"

namespace riw::synth {

LidarConfig LidarConfig::ideal() {
  LidarConfig c;
  c.range_noise_sigma = 0.02;
  c.range_noise_per_m = 0.0;
  c.beam_elevation_sigma_deg = 0.0;
  c.beam_range_bias_sigma = 0.0;
  c.beam_gain_sigma = 0.0;
  c.dropout_rate = 0.0;
  c.detection_threshold = 0.0;
  c.specular_loss = 0.0;
  c.volume_returns = false;
  c.intensity_incidence_floor = 0.2;
  c.intensity_range_decay = 0.0;
  c.intensity_noise = 0.0;
  c.intensity_quantum = 0.0;
  return c;
}

void LidarConfig::read(ConfigReader& section) {
  std::string model = "realistic";
  section.getChoice("model", model, {"realistic", "ideal"});
  if (model == "ideal") *this = ideal();
  section.get("azimuth_steps", azimuth_steps, 16, 20000)
      .get("max_range", max_range, 1.0, 1000.0)
      .get("min_range", min_range, 0.0, 100.0)
      .get("range_noise_sigma", range_noise_sigma, 0.0, 1.0)
      .get("range_noise_per_m", range_noise_per_m, 0.0, 0.1)
      .get("calibration_seed", calibration_seed)
      .get("beam_elevation_sigma_deg", beam_elevation_sigma_deg, 0.0, 2.0)
      .get("beam_range_bias_sigma", beam_range_bias_sigma, 0.0, 0.5)
      .get("beam_gain_sigma", beam_gain_sigma, 0.0, 2.0)
      .get("dropout_rate", dropout_rate, 0.0, 1.0)
      .get("detection_threshold", detection_threshold, 0.0, 1.0)
      .get("detection_softness", detection_softness, 0.01, 5.0)
      .get("specular_loss", specular_loss, 0.0, 1.0)
      .get("volume_returns", volume_returns)
      .get("intensity_incidence_floor", intensity_incidence_floor, 0.0, 1.0)
      .get("intensity_range_decay", intensity_range_decay, 0.0, 1e6)
      .get("intensity_noise", intensity_noise, 0.0, 1.0)
      .get("intensity_quantum", intensity_quantum, 0.0, 0.5);
}

LidarBeamCalibration lidarBeamCalibration(const LidarConfig& config) {
  const std::vector<double> nominal = config.elevations_deg.empty() ? hdl64Elevations() : config.elevations_deg;
  LidarBeamCalibration cal;
  for (size_t b = 0; b < nominal.size(); ++b) {
    const uint64_t h = hash3(config.calibration_seed, 0xCA1Bull, b);
    cal.elevation_deg.push_back(nominal[b] + config.beam_elevation_sigma_deg * hashToNormal(hash3(h, 1, 0)));
    cal.range_bias_m.push_back(config.beam_range_bias_sigma * hashToNormal(hash3(h, 2, 0)));
    cal.gain.push_back(std::exp(config.beam_gain_sigma * hashToNormal(hash3(h, 3, 0))));
  }
  return cal;
}

double lidarDetectionProbability(double power, const LidarConfig& config) {
  if (config.detection_threshold <= 0) return 1.0;
  if (power <= 0) return 0.0;
  return 1.0 / (1.0 + std::pow(config.detection_threshold / power, 1.0 / std::max(config.detection_softness, 1e-3)));
}

double lidarReturnStrength(double reflectivity, double cos_incidence, double gain, double range) {
  const double falloff = range > 10.0 ? (10.0 / range) * (10.0 / range) : 1.0;
  return reflectivity * cos_incidence * gain * falloff;
}

LidarScan SceneRenderer::scanLidar(size_t frame, const LidarConfig& config) {
  const Scene& s = impl_->scene;
  setTime(s.frameTime(frame));
  return scanLidarAt(s.veloPose(frame), config, hash3(config.noise_seed, 0x11DA5ull, frame));
}

LidarScan SceneRenderer::scanLidarAt(const SE3& T_world_velo, const LidarConfig& config, uint64_t noise_seed) {
  const Impl& im = *impl_;
  const Scene& scene = im.scene;
  const LidarBeamCalibration cal = lidarBeamCalibration(config);
  const int beams = static_cast<int>(cal.elevation_deg.size()), cols = config.azimuth_steps;
  if (cols <= 0 || beams <= 0) throw Error("synth: LiDAR needs beams and azimuth steps");
  struct Ret {
    Eigen::Vector3f p;
    float refl, range, true_range, cosi;
    uint32_t label;
    uint16_t col, mat;
  };
  std::vector<std::vector<Ret>> per_beam(static_cast<size_t>(beams));
  const Eigen::Matrix3f R = T_world_velo.rotation().cast<float>();
  const Eigen::Vector3f org = T_world_velo.translation().cast<float>();
  const float rmin = static_cast<float>(config.min_range), rmax = static_cast<float>(config.max_range);
  const uint64_t drop_seed = noise_seed ^ 0xD409D5EEDull, refl_seed = noise_seed ^ 0x1E75EEDull;
  const double keep_random = 1.0 - std::clamp(config.dropout_rate, 0.0, 1.0);
  tbb::parallel_for(tbb::blocked_range<int>(0, beams, 1), [&](const tbb::blocked_range<int>& br) {
    for (int b = br.begin(); b < br.end(); ++b) {
      auto& out = per_beam[static_cast<size_t>(b)];
      out.reserve(static_cast<size_t>(cols));
      const double e = cal.elevation_deg[static_cast<size_t>(b)] * M_PI / 180.0;
      const double bias = cal.range_bias_m[static_cast<size_t>(b)], gain = cal.gain[static_cast<size_t>(b)];
      Eigen::Vector3f d_v[16], d_w[16];
      int valid[16];
      RayHit hits[16];
      for (int c0 = 0; c0 < cols; c0 += 16) {  // 16 neighbouring azimuths per ray packet
        for (int k = 0; k < 16; ++k) {
          const int c = c0 + k;
          valid[k] = c < cols ? 1 : 0;
          // Clockwise spin starting behind the car (azimuth +pi), like the KITTI scans.
          const double az = M_PI - 2.0 * M_PI * (c + 0.5) / cols;
          d_v[k] = Eigen::Vector3f(static_cast<float>(std::cos(e) * std::cos(az)), static_cast<float>(std::cos(e) * std::sin(az)),
                                   static_cast<float>(std::sin(e)));
          d_w[k] = R * d_v[k];
        }
        im.intersect16(org, d_w, valid, rmin, rmax, hits);
        for (int k = 0; k < 16; ++k) {
          const int c = c0 + k;
          const RayHit& hit = hits[k];
          if (!valid[k] || !hit.hit()) continue;
          const uint64_t ub = static_cast<uint64_t>(b), uc = static_cast<uint64_t>(c);
          const double sigma = config.range_noise_sigma + config.range_noise_per_m * hit.t;
          float r = static_cast<float>(hit.t + bias + sigma * hashToNormal(raySeed(noise_seed, ub, uc)));
          if (r < rmin || r > rmax) continue;
          const SceneObject& o = scene.objects[static_cast<size_t>(hit.object)];
          const uint16_t mi = im.materialOf(hit);
          const Material& m = scene.materials[mi];
          const float cosi = std::abs(im.worldNormal(hit).dot(d_w[k]));
          if (config.volume_returns && m.lidar_penetration > 0) {  // grass blades, leaves
            const double depth = m.lidar_penetration * hashToUnit(raySeed(noise_seed ^ 0x7E6E7ull, ub, uc));
            r += static_cast<float>(std::min(depth / std::max(static_cast<double>(cosi), 0.05), std::min(10.0 * m.lidar_penetration, 0.5)));
            if (r > rmax) continue;
          }
          double keep = keep_random * lidarDetectionProbability(lidarReturnStrength(m.lidar_reflectivity, cosi, gain, hit.t), config);
          keep *= 1.0 - std::clamp(config.specular_loss * m.specular * m.specular * (1.0 - 0.5 * cosi), 0.0, 1.0);
          if (keep < 1.0 && hashToUnit(raySeed(drop_seed, ub, uc)) >= keep) continue;
          const double f = config.intensity_incidence_floor;
          double refl = m.lidar_reflectivity * (f + (1.0 - f) * cosi) * gain;
          if (config.intensity_range_decay > 0) refl *= std::exp(-hit.t / config.intensity_range_decay);
          if (config.intensity_noise > 0) {
            const uint64_t h = raySeed(refl_seed, ub, uc);
            refl = refl * (1.0 + config.intensity_noise * hashToNormal(h)) + 0.25 * config.intensity_noise * hashToNormal(splitmix64(h));
          }
          refl = std::clamp(refl, 0.0, 1.0);
          if (config.intensity_quantum > 0) refl = std::round(refl / config.intensity_quantum) * config.intensity_quantum;
          out.push_back({d_v[k] * r, static_cast<float>(refl), r, hit.t, cosi, makeLabel(o.semantic_class, o.instance_id),
                         static_cast<uint16_t>(c), mi});
        }
      }
    }
  });
  LidarScan scan;
  size_t n = 0;
  for (const auto& v : per_beam) n += v.size();
  scan.cloud.reserve(n);
  scan.cloud.label.reserve(n);
  scan.ring.reserve(n);
  for (int b = 0; b < beams; ++b)
    for (const Ret& r : per_beam[static_cast<size_t>(b)]) {
      scan.cloud.push(r.p, r.refl);
      scan.cloud.label.push_back(r.label);
      scan.ring.push_back(static_cast<uint16_t>(b));
      scan.column.push_back(r.col);
      scan.range.push_back(r.range);
      scan.true_range.push_back(r.true_range);
      scan.incidence_cos.push_back(r.cosi);
      scan.material.push_back(r.mat);
    }
  return scan;
}

}  // namespace riw::synth
