#pragma once
// Compact spherical range image of one LiDAR scan in its sensor frame (z up), as used by
// Removert (Kim & Kim, "Remove, then Revert", IROS 2020, Sec. III-A): pixel (row, col) holds the
// smallest range measured along the directions it covers. Rows run from elevation_max down to
// elevation_min, columns over azimuth [-pi, pi). Ranges are stored in centimetres (uint16; 0 = no
// return), so a 0.2 deg x 0.4 deg image of an HDL-64E scan takes ~250 KB.
#include <riw/core/point_cloud.hpp>

#include <Eigen/Core>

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
  /// Smallest measured range (m) within +-half_window pixels (azimuth wraps); nullopt when none
  /// of those pixels holds a return.
  std::optional<float> minRangeAround(int row, int col, int half_window) const;

  int width() const { return width_; }
  int height() const { return height_; }
  size_t memoryBytes() const { return ranges_cm_.size() * sizeof(uint16_t); }

 private:
  float inv_az_step_, inv_el_step_, el_max_;
  int width_, height_;
  std::vector<uint16_t> ranges_cm_;  // row-major, 0 = empty
};

/// atan2 to ~1e-5 rad (Abramowitz & Stegun 4.4.47 on [-1, 1] with octant reduction), several
/// times faster than std::atan2; the range image pixels are > 3e-3 rad.
float fastAtan2(float y, float x);

}  // namespace riw::slam
