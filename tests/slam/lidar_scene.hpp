#pragma once
// A small ray-cast LiDAR scene for the LiDAR odometry tests: a street (ground plane, two facades,
// end walls) lined with poles, scanned by a 64-beam spinning sensor with the KITTI HDL-64 point
// order (ring by ring, azimuth increasing from straight ahead). Ranges are exact (optionally
// with Gaussian noise), so a registration has a known answer.
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace riw::slam::lidar::test_scene {

struct Pole {
  double x, y, radius;
};

struct Street {
  double ground_z = -1.73;   // in the world frame (sensor height 1.73 m at the start)
  double half_width = 9.0;   // facades at y = +-half_width
  double end_x = 70.0;       // end walls at x = +-end_x
  std::vector<Pole> poles;
  /// Facade recesses (doorways): every `recess_spacing` m a 1.5 m wide, 0.6 m deep step in the
  /// facades, which gives the walls vertical edges.
  double recess_spacing = 7.0;

  static Street standard() {
    Street s;
    for (double x = -60; x <= 60; x += 6.5) {
      s.poles.push_back({x, 6.5, 0.15});
      s.poles.push_back({x + 3.0, -6.8, 0.2});
    }
    return s;
  }

  /// First hit of the ray o + t d (|d| = 1) with t in (0, max_range], or +inf.
  double cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_range) const {
    double best = std::numeric_limits<double>::infinity();
    auto take = [&](double t) {
      if (t > 1e-6 && t < best && t <= max_range) best = t;
    };
    if (std::abs(d.z()) > 1e-12) take((ground_z - o.z()) / d.z());
    if (std::abs(d.x()) > 1e-12) {
      take((end_x - o.x()) / d.x());
      take((-end_x - o.x()) / d.x());
    }
    if (std::abs(d.y()) > 1e-12) {
      for (double side : {1.0, -1.0}) {
        // Facade plane, or the recessed plane inside a doorway.
        const double t = (side * half_width - o.y()) / d.y();
        const double x = o.x() + t * d.x();
        const double phase = std::fmod(std::abs(x), recess_spacing);
        if (phase > 1.5) {
          take(t);
        } else {
          const double t_in = (side * (half_width + 0.6) - o.y()) / d.y();
          take(t_in);
          // The doorway's side walls (x = const planes between the two facade planes).
          for (double wall_x : {std::copysign(std::floor(std::abs(x) / recess_spacing) * recess_spacing, x),
                                std::copysign(std::floor(std::abs(x) / recess_spacing) * recess_spacing + 1.5, x)}) {
            if (std::abs(d.x()) < 1e-12) continue;
            const double tw = (wall_x - o.x()) / d.x();
            const double y = o.y() + tw * d.y();
            if (side * y > half_width && side * y < half_width + 0.6) take(tw);
          }
        }
      }
    }
    for (const Pole& p : poles) {
      const double ox = o.x() - p.x, oy = o.y() - p.y;
      const double a = d.x() * d.x() + d.y() * d.y();
      if (a < 1e-12) continue;
      const double b = 2 * (ox * d.x() + oy * d.y()), c = ox * ox + oy * oy - p.radius * p.radius;
      const double disc = b * b - 4 * a * c;
      if (disc < 0) continue;
      take((-b - std::sqrt(disc)) / (2 * a));
    }
    return best;
  }
};

struct SensorModel {
  int rings = 64;
  int steps = 1800;  // azimuth samples per ring
  double fov_up_deg = 2.0, fov_down_deg = -24.8;
  double max_range = 100.0;
  double noise_sigma = 0.0;  // m, along the ray
};

/// Scan of the street from T_world_sensor, in the sensor frame, KITTI point order.
inline PointCloud scan(const Street& street, const SE3& T_world_sensor, const SensorModel& model = {},
                       unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  PointCloud cloud;
  const Eigen::Matrix3d R = T_world_sensor.rotation();
  const Eigen::Vector3d o = T_world_sensor.translation();
  for (int r = 0; r < model.rings; ++r) {
    const double el = (model.fov_up_deg + (model.fov_down_deg - model.fov_up_deg) * r / (model.rings - 1)) * M_PI / 180.0;
    for (int s = 0; s < model.steps; ++s) {
      double az = 2.0 * M_PI * (s + 0.5) / model.steps;
      if (az > M_PI) az -= 2.0 * M_PI;
      const Eigen::Vector3d d_sensor(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      double t = street.cast(o, R * d_sensor, model.max_range);
      if (!std::isfinite(t)) continue;
      if (model.noise_sigma > 0) t += noise(rng) * model.noise_sigma;
      cloud.push((t * d_sensor).cast<float>(), 0.5f);
    }
  }
  return cloud;
}

}  // namespace riw::slam::lidar::test_scene
