#include <riw/slam/map/range_image.hpp>

#include <algorithm>
#include <cmath>

namespace riw::slam {

namespace {
constexpr double kDegToRad = M_PI / 180.0;
constexpr float kMaxRangeCm = 65535.f;
}  // namespace

int RangeImageGeometry::width() const { return static_cast<int>(std::ceil(360.0 / azimuth_step_deg - 1e-9)); }
int RangeImageGeometry::height() const {
  return static_cast<int>(std::ceil((elevation_max_deg - elevation_min_deg) / elevation_step_deg - 1e-9));
}

float fastAtan2(float y, float x) {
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

SphericalRangeImage::SphericalRangeImage(const RangeImageGeometry& g)
    : inv_az_step_(static_cast<float>(1.0 / (g.azimuth_step_deg * kDegToRad))),
      inv_el_step_(static_cast<float>(1.0 / (g.elevation_step_deg * kDegToRad))),
      el_max_(static_cast<float>(g.elevation_max_deg * kDegToRad)),
      width_(g.width()),
      height_(g.height()),
      ranges_cm_(static_cast<size_t>(width_) * static_cast<size_t>(height_), 0) {}

std::optional<RangePixel> SphericalRangeImage::project(const Eigen::Vector3f& p) const {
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

void SphericalRangeImage::add(const Eigen::Vector3f& p) {
  if (!p.allFinite()) return;
  const std::optional<RangePixel> px = project(p);
  if (!px) return;
  const uint16_t cm = static_cast<uint16_t>(std::clamp(std::round(px->range * 100.f), 1.f, kMaxRangeCm));
  uint16_t& cell = ranges_cm_[static_cast<size_t>(px->row) * width_ + px->col];
  if (cell == 0 || cm < cell) cell = cm;
}

std::optional<float> SphericalRangeImage::minRangeAround(int row, int col, int half_window) const {
  uint16_t best = 0;
  for (int r = std::max(0, row - half_window); r <= std::min(height_ - 1, row + half_window); ++r) {
    const uint16_t* line = ranges_cm_.data() + static_cast<size_t>(r) * width_;
    for (int dc = -half_window; dc <= half_window; ++dc) {
      int c = col + dc;
      if (c < 0) c += width_;
      if (c >= width_) c -= width_;
      const uint16_t v = line[c];
      if (v != 0 && (best == 0 || v < best)) best = v;
    }
  }
  if (best == 0) return std::nullopt;
  return static_cast<float>(best) * 0.01f;
}

}  // namespace riw::slam
