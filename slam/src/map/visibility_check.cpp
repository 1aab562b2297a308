#include <riw/core/config.hpp>
#include <riw/core/error.hpp>
#include <riw/core/timing.hpp>
#include <riw/slam/map/visibility_check.hpp>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>

namespace riw::slam {

void VisibilityConfig::read(ConfigReader& section) {
  section.get("enabled", enabled)
      .get("azimuth_step_deg", image.azimuth_step_deg, 0.01, 10.0)
      .get("elevation_step_deg", image.elevation_step_deg, 0.01, 10.0)
      .get("elevation_min_deg", image.elevation_min_deg, -90.0, 90.0)
      .get("elevation_max_deg", image.elevation_max_deg, -90.0, 90.0)
      .get("min_range", min_range, 0.0, 100.0)
      .get("max_range", max_range, 1.0, 650.0)
      .get("half_window", half_window, 0, 10)
      .get("margin", margin, 0.0, 10.0)
      .get("margin_ratio", margin_ratio, 0.0, 1.0)
      .get("min_see_through", min_see_through, 1, 1000)
      .get("min_see_through_fraction", min_see_through_fraction, 0.0, 1.0)
      .get("test_ground", test_ground)
      .get("ground_exempt_height", ground_exempt_height, 0.0, 5.0)
      .get("ground_cell", ground_cell, 0.05, 10.0)
      .get("ground_window_cells", ground_window_cells, 0, 20)
      .get("ground_plane", ground_plane)
      .get("propagate_max_drop", propagate_max_drop, 0.0, 5.0)
      .get("propagate_radius_cells", propagate_radius_cells, 0, 5)
      .get("propagate_max_height", propagate_max_height, 0.0, 10.0);
}

VisibilityCheck::VisibilityCheck(const VisibilityConfig& config) : config_(config) {
  if (!(config.image.elevation_max_deg > config.image.elevation_min_deg) || !(config.max_range > config.min_range))
    throw Error("VisibilityCheck: elevation_max_deg must exceed elevation_min_deg and max_range min_range");
}

void VisibilityCheck::addScan(const PointCloud& scan_sensor, const SE3& T_world_sensor) {
  StoredScan s{T_world_sensor.rotation().transpose().cast<float>(), T_world_sensor.translation().cast<float>(),
               SphericalRangeImage(config_.image)};
  for (const Eigen::Vector3f& p : scan_sensor.xyz) s.image.add(p);
  scans_.push_back(std::move(s));
}

void VisibilityCheck::addScanWorld(const PointCloud& scan_world, const Eigen::Vector3d& origin) {
  StoredScan s{Eigen::Matrix3f::Identity(), origin.cast<float>(), SphericalRangeImage(config_.image)};
  for (const Eigen::Vector3f& p : scan_world.xyz) s.image.add(p - s.origin);
  scans_.push_back(std::move(s));
}

size_t VisibilityCheck::memoryBytes() const {
  size_t n = 0;
  for (const StoredScan& s : scans_) n += s.image.memoryBytes() + sizeof(StoredScan);
  return n;
}

VisibilityCheck::Verdict VisibilityCheck::observeScan(size_t k, const Eigen::Vector3f& p) const {
  const float min_r2 = static_cast<float>(config_.min_range * config_.min_range);
  const float max_r2 = static_cast<float>(config_.max_range * config_.max_range);
  const StoredScan& s = scans_[k];
  const Eigen::Vector3f d = p - s.origin;
  const float r2 = d.squaredNorm();
  if (r2 < min_r2 || r2 > max_r2) return Verdict::kNotCounted;
  const std::optional<RangePixel> px = s.image.project(s.R_sensor_world * d);
  if (!px) return Verdict::kNotCounted;
  const std::optional<float> measured = s.image.minRangeAround(px->row, px->col, config_.half_window);
  const float m = std::max(static_cast<float>(config_.margin), static_cast<float>(config_.margin_ratio) * px->range);
  if (!measured) return Verdict::kNoReturn;
  if (*measured > px->range + m) return Verdict::kThrough;
  if (*measured >= px->range - m) return Verdict::kSeen;
  return Verdict::kOccluded;
}

PointVisibility VisibilityCheck::observe(const Eigen::Vector3f& p) const {
  PointVisibility v;
  for (size_t k = 0; k < scans_.size(); ++k) {
    switch (observeScan(k, p)) {
      case Verdict::kThrough: ++v.through; break;
      case Verdict::kSeen: ++v.seen; break;
      case Verdict::kOccluded: ++v.occluded; break;
      case Verdict::kNoReturn: ++v.no_return; break;
      case Verdict::kNotCounted: break;
    }
  }
  return v;
}

bool VisibilityCheck::isDynamic(const PointVisibility& v) const {
  return v.through >= config_.min_see_through &&
         v.through >= config_.min_see_through_fraction * static_cast<double>(v.through + v.seen);
}

std::vector<uint8_t> VisibilityCheck::dynamicFlags(const std::vector<Eigen::Vector3f>& points,
                                                   const std::vector<uint8_t>& skip, VisibilityStats* stats) const {
  if (!skip.empty() && skip.size() != points.size())
    throw Error("VisibilityCheck::dynamicFlags: skip flags do not match the points");
  Stopwatch watch;
  std::vector<uint8_t> dynamic(points.size(), 0);
  std::atomic<size_t> tested{0}, projections{0}, removed{0};
  tbb::parallel_for(tbb::blocked_range<size_t>(0, points.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
    size_t t = 0, proj = 0, rem = 0;
    for (size_t i = r.begin(); i != r.end(); ++i) {
      if ((!skip.empty() && skip[i]) || !points[i].allFinite()) continue;
      ++t;
      const PointVisibility v = observe(points[i]);
      proj += static_cast<size_t>(v.projected());
      if (isDynamic(v)) dynamic[i] = 1, ++rem;
    }
    tested += t, projections += proj, removed += rem;
  });
  if (stats) {
    stats->points = points.size();
    stats->tested = tested;
    stats->projections = projections;
    stats->removed = removed;
    stats->ms = watch.elapsedMs();
  }
  return dynamic;
}

}  // namespace riw::slam
