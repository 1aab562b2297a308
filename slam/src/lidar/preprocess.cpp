#include <riw/slam/lidar/preprocess.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace riw::slam::lidar {
namespace {

constexpr double kTwoPi = 2.0 * M_PI;

double wrapTwoPi(double a) {
  a = std::fmod(a, kTwoPi);
  return a < 0 ? a + kTwoPi : a;
}

std::vector<int> ringsFromElevation(const std::vector<Eigen::Vector3f>& points, const RingConfig& config) {
  std::vector<int> rings(points.size(), -1);
  const double up = config.fov_up_deg * M_PI / 180.0, down = config.fov_down_deg * M_PI / 180.0;
  const double bin = (up - down) / config.num_rings;
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f& p = points[i];
    const double elevation = std::atan2(p.z(), std::hypot(p.x(), p.y()));
    // Ring 0 is the top beam, as in sensor order.
    const int r = static_cast<int>(std::floor((up - elevation) / bin));
    if (r >= 0 && r < config.num_rings) rings[i] = r;
  }
  return rings;
}

/// A new ring starts where the azimuth, measured from the first point in the dominant turning
/// direction, wraps past 2*pi back to ~0.
std::vector<int> ringsFromOrder(const std::vector<float>& azimuth, int* count) {
  std::vector<int> rings(azimuth.size(), 0);
  if (azimuth.empty()) {
    *count = 0;
    return rings;
  }
  long increasing = 0;
  for (size_t i = 1; i < azimuth.size(); ++i) {
    const float step = azimuth[i] - azimuth[i - 1];
    if (std::abs(step) < 0.1f) increasing += step > 0 ? 1 : -1;
  }
  const double direction = increasing >= 0 ? 1.0 : -1.0;
  int ring = 0;
  double previous = 0.0;
  for (size_t i = 0; i < azimuth.size(); ++i) {
    const double a = wrapTwoPi(direction * (azimuth[i] - azimuth[0]));
    if (i > 0 && previous - a > M_PI) ++ring;
    rings[i] = ring;
    previous = a;
  }
  *count = ring + 1;
  return rings;
}

std::vector<float> azimuths(const std::vector<Eigen::Vector3f>& points) {
  std::vector<float> azimuth(points.size());
  for (size_t i = 0; i < points.size(); ++i) azimuth[i] = std::atan2(points[i].y(), points[i].x());
  return azimuth;
}

std::vector<int> computeRingsFrom(const std::vector<Eigen::Vector3f>& points, const std::vector<float>& azimuth,
                                  const RingConfig& config, int* num_rings, bool* from_order) {
  int count = config.num_rings;
  bool ordered = false;
  std::vector<int> rings;
  if (config.mode == "order" || config.mode == "auto") {
    rings = ringsFromOrder(azimuth, &count);
    ordered = true;
    const bool plausible = count >= config.num_rings / 2 && count <= config.num_rings * 3 / 2;
    if (config.mode == "auto" && !plausible) {
      count = config.num_rings;
      ordered = false;
      rings = ringsFromElevation(points, config);
    }
  } else {
    rings = ringsFromElevation(points, config);
  }
  if (num_rings) *num_rings = count;
  if (from_order) *from_order = ordered;
  return rings;
}

float sweepTimeFromAzimuth(double azimuth, const SweepTimeConfig& config) {
  const double start = config.start_azimuth_deg * M_PI / 180.0;
  const double s = wrapTwoPi(config.direction * (azimuth - start)) / kTwoPi;
  return static_cast<float>(std::min(s, 1.0 - 1e-7));
}

}  // namespace

size_t markMovingFromLabels(PointCloud& cloud) {
  if (!cloud.hasLabels()) return 0;
  cloud.dynamic.assign(cloud.size(), 0);
  size_t n = 0;
  for (size_t i = 0; i < cloud.size(); ++i) {
    if (isMovingClass(labelClass(cloud.label[i]))) {
      cloud.dynamic[i] = 1;
      ++n;
    }
  }
  return n;
}

std::vector<Eigen::Vector3f> filterPoints(const PointCloud& cloud, const PreprocessConfig& config) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(cloud.size());
  const bool has_flags = cloud.dynamic.size() == cloud.size();
  const double min_sq = config.min_range * config.min_range, max_sq = config.max_range * config.max_range;
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud.xyz[i];
    if (!p.allFinite()) continue;
    const double sq = p.squaredNorm();
    if (sq < min_sq || sq > max_sq) continue;
    if (config.drop_dynamic && has_flags && cloud.dynamic[i]) continue;
    out.push_back(p);
  }
  return out;
}

std::vector<int> computeRings(const std::vector<Eigen::Vector3f>& points, const RingConfig& config, int* num_rings,
                              bool* from_order) {
  return computeRingsFrom(points, azimuths(points), config, num_rings, from_order);
}

float sweepTime(const Eigen::Vector3f& p, const SweepTimeConfig& config) {
  return sweepTimeFromAzimuth(std::atan2(p.y(), p.x()), config);
}

RingScan buildRingScan(const std::vector<Eigen::Vector3f>& points, const RingConfig& ring_config,
                       const SweepTimeConfig& time_config) {
  const std::vector<float> azimuth = azimuths(points);
  int num_rings = 0;
  bool in_order = false;
  const std::vector<int> rings = computeRingsFrom(points, azimuth, ring_config, &num_rings, &in_order);
  RingScan scan;
  scan.points.reserve(points.size());
  scan.time.reserve(points.size());
  scan.ring_begin.push_back(0);
  if (in_order) {
    // Rings are contiguous runs already: copy through.
    for (size_t i = 0; i < points.size(); ++i) {
      if (i > 0 && rings[i] != rings[i - 1]) scan.ring_begin.push_back(static_cast<uint32_t>(i));
      scan.points.push_back(points[i]);
      scan.time.push_back(sweepTimeFromAzimuth(azimuth[i], time_config));
    }
    if (!points.empty()) scan.ring_begin.push_back(static_cast<uint32_t>(points.size()));
    return scan;
  }
  std::vector<std::vector<uint32_t>> members(std::max(num_rings, 0));
  for (size_t i = 0; i < points.size(); ++i)
    if (rings[i] >= 0 && rings[i] < num_rings) members[rings[i]].push_back(static_cast<uint32_t>(i));
  std::vector<float> times;
  for (auto& ring : members) {
    times.resize(ring.size());
    for (size_t k = 0; k < ring.size(); ++k) times[k] = sweepTimeFromAzimuth(azimuth[ring[k]], time_config);
    std::vector<uint32_t> order(ring.size());
    std::iota(order.begin(), order.end(), 0u);
    std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return times[a] < times[b]; });
    for (uint32_t k : order) {
      scan.points.push_back(points[ring[k]]);
      scan.time.push_back(times[k]);
    }
    scan.ring_begin.push_back(static_cast<uint32_t>(scan.points.size()));
  }
  return scan;
}

}  // namespace riw::slam::lidar
