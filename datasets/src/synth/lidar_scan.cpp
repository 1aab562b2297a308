// HDL-64E-like LiDAR: 64 beams x azimuth_steps columns cast from the Velodyne origin at the
// frame time; range noise is a per-ray hash, so the scan does not depend on thread order.
// Reflectance = material reflectivity * (0.2 + 0.8 cos(incidence)), clamped to [0, 1].
#include <riw/core/error.hpp>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "embree_scene.hpp"
#include "random.hpp"

namespace riw::synth {

LidarScan SceneRenderer::scanLidar(size_t frame, const LidarConfig& config) {
  const Scene& s = impl_->scene;
  setTime(s.frameTime(frame));
  return scanLidarAt(s.veloPose(frame), config, hash3(config.noise_seed, 0x11DA5ull, frame));
}

LidarScan SceneRenderer::scanLidarAt(const SE3& T_world_velo, const LidarConfig& config, uint64_t noise_seed) {
  const Impl& im = *impl_;
  const Scene& scene = im.scene;
  const std::vector<double> elev = config.elevations_deg.empty() ? hdl64Elevations() : config.elevations_deg;
  const int beams = static_cast<int>(elev.size()), cols = config.azimuth_steps;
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
  tbb::parallel_for(tbb::blocked_range<int>(0, beams, 1), [&](const tbb::blocked_range<int>& br) {
    for (int b = br.begin(); b < br.end(); ++b) {
      auto& out = per_beam[static_cast<size_t>(b)];
      out.reserve(static_cast<size_t>(cols));
      const double e = elev[static_cast<size_t>(b)] * M_PI / 180.0;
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
          const float noise = static_cast<float>(config.range_noise_sigma *
                                                 hashToNormal(raySeed(noise_seed, static_cast<uint64_t>(b), static_cast<uint64_t>(c))));
          const float r = hit.t + noise;
          if (r < rmin || r > rmax) continue;
          const SceneObject& o = scene.objects[static_cast<size_t>(hit.object)];
          const uint16_t mi = im.materialOf(hit);
          const float cosi = std::abs(im.worldNormal(hit).dot(d_w[k]));
          const float refl = std::clamp(scene.materials[mi].lidar_reflectivity * (0.2f + 0.8f * cosi), 0.0f, 1.0f);
          out.push_back({d_v[k] * r, refl, r, hit.t, cosi, makeLabel(o.semantic_class, o.instance_id), static_cast<uint16_t>(c), mi});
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
