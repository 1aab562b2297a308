#pragma once
// Compact spherical range image of one LiDAR scan in its sensor frame (z up), as used by
// Removert (Kim & Kim, "Remove, then Revert", IROS 2020, Sec. III-A): pixel (row, col) holds the
// smallest range measured along the directions it covers. Rows run from elevation_max down to
// elevation_min, columns over azimuth [-pi, pi). Ranges are stored in centimetres (uint16; 0 = no
// return), so a 0.2 deg x 0.4 deg image of an HDL-64E scan takes ~250 KB.
#include <riw/core/point_cloud.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

namespace riw::slam {

struct RangeImageGeometry {
  double azimuth_step_deg = 0.2;
  double elevation_step_deg = 0.4;
  double elevation_min_deg = -25.0;  // HDL-64E: about -24.8 deg
  double elevation_max_deg = 3.0;    // HDL-64E: about +2 deg

  int width() const;
  int height() const;
};

struct RangePixel {
  int row = 0, col = 0;
  float range = 0;  // m, of the projected point
};

class SphericalRangeImage {
 public:
  explicit SphericalRangeImage(const RangeImageGeometry& geometry = {});

  /// Pixel of a sensor-frame point; nullopt outside the elevation span or at the origin.
  std::optional<RangePixel> project(const Eigen::Vector3f& p_sensor) const;
  /// Records a measured point (sensor frame); a pixel keeps its smallest range.
  void add(const Eigen::Vector3f& p_sensor);
  /// Records a measured point at its pixel (from project()); true when it is now the pixel's
  /// nearest return (callers that keep per-pixel data along with the range, as
  /// lidar_motion::NeighbourImage does, then update theirs).
  bool addAt(const RangePixel& pixel);
  /// Empties every pixel (the buffer is kept: a fresh 250 KB image per scan costs page faults).
  void clear();
  /// Row-major pixel id of (row, col).
  size_t pixelId(int row, int col) const { return static_cast<size_t>(row) * static_cast<size_t>(width_) + static_cast<size_t>(col); }
  /// Smallest measured range (m) within +-half_window pixels (azimuth wraps); nullopt when none
  /// of those pixels holds a return.
  std::optional<float> minRangeAround(int row, int col, int half_window) const;
  /// The measured range of a pixel (m), nullopt when it holds no return.
  std::optional<float> rangeAt(int row, int col) const {
    const uint16_t v = ranges_cm_[pixelId(row, col)];
    if (v == 0) return std::nullopt;
    return static_cast<float>(v) * 0.01f;
  }
  /// The image whose pixel (row, col) holds minRangeAround(row, col, half_window) of this one,
  /// for callers that ask it of many points: one read per point instead of a window's.
  SphericalRangeImage minFiltered(int half_window) const;

  int width() const { return width_; }
  int height() const { return height_; }
  size_t memoryBytes() const { return ranges_cm_.size() * sizeof(uint16_t); }

 private:
  float inv_az_step_, inv_el_step_, el_max_;
  int width_, height_;
  std::vector<uint16_t> ranges_cm_;  // row-major, 0 = empty
};

/// atan2 to ~1e-5 rad (Abramowitz & Stegun 4.4.47 on [-1, 1] with octant reduction), several
/// times faster than std::atan2; the range image pixels are > 3e-3 rad. Inline, as project():
/// both run once or twice per point of every scan the motion tests read.
inline float fastAtan2(float y, float x) {
  const float ax = std::abs(x), ay = std::abs(y);
  const float hi = std::max(ax, ay);
  if (hi == 0.f) return 0.f;
  const float t = std::min(ax, ay) / hi;  // in [0, 1]
  const float t2 = t * t;
  // A&S 4.4.47: atan t = t (a1 + a3 t^2 + a5 t^4 + a7 t^6 + a9 t^8), |error| <= 1e-5.
  float a = t * (0.9998660f + t2 * (-0.3302995f + t2 * (0.1801410f + t2 * (-0.0851330f + t2 * 0.0208351f))));
  if (ay > ax) a = static_cast<float>(M_PI_2) - a;
  if (x < 0.f) a = static_cast<float>(M_PI) - a;
  return y < 0.f ? -a : a;
}

inline std::optional<RangePixel> SphericalRangeImage::project(const Eigen::Vector3f& p) const {
  const float xy = std::sqrt(p.x() * p.x() + p.y() * p.y());
  const float range = std::sqrt(xy * xy + p.z() * p.z());
  if (!(range > 0.f)) return std::nullopt;
  const float row_f = (el_max_ - fastAtan2(p.z(), xy)) * inv_el_step_;
  if (!(row_f >= 0.f) || row_f >= static_cast<float>(height_)) return std::nullopt;
  int col = static_cast<int>((fastAtan2(p.y(), p.x()) + static_cast<float>(M_PI)) * inv_az_step_);
  if (col >= width_) col -= width_;  // azimuth pi
  if (col < 0) col = 0;
  return RangePixel{static_cast<int>(row_f), col, range};
}

}  // namespace riw::slam
