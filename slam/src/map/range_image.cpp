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

SphericalRangeImage::SphericalRangeImage(const RangeImageGeometry& g)
    : inv_az_step_(static_cast<float>(1.0 / (g.azimuth_step_deg * kDegToRad))),
      inv_el_step_(static_cast<float>(1.0 / (g.elevation_step_deg * kDegToRad))),
      el_max_(static_cast<float>(g.elevation_max_deg * kDegToRad)),
      width_(g.width()),
      height_(g.height()),
      ranges_cm_(static_cast<size_t>(width_) * static_cast<size_t>(height_), 0) {}

void SphericalRangeImage::add(const Eigen::Vector3f& p) {
  if (!p.allFinite()) return;
  const std::optional<RangePixel> px = project(p);
  if (px) addAt(*px);
}

void SphericalRangeImage::clear() { std::fill(ranges_cm_.begin(), ranges_cm_.end(), uint16_t{0}); }

bool SphericalRangeImage::addAt(const RangePixel& px) {
  // + 0.5 and truncation round the positive range (std::round was 3 % of the LiDAR motion test).
  const uint16_t cm = static_cast<uint16_t>(std::clamp(px.range * 100.f + 0.5f, 1.f, kMaxRangeCm));
  uint16_t& cell = ranges_cm_[pixelId(px.row, px.col)];
  if (cell != 0 && cm >= cell) return false;
  cell = cm;
  return true;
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

SphericalRangeImage SphericalRangeImage::minFiltered(int half_window) const {
  SphericalRangeImage out = *this;
  if (half_window <= 0) return out;
  // Separable: azimuth (wrapping), then elevation. Shifted by one, an empty pixel (0) becomes
  // 65535 and never wins a minimum unless the whole window is empty, when it shifts back to 0.
  const int w = width_, h = height_, k = std::min(half_window, (w - 1) / 2);
  std::vector<uint16_t> shifted(ranges_cm_.size()), across(ranges_cm_.size());
  for (size_t i = 0; i < ranges_cm_.size(); ++i) shifted[i] = static_cast<uint16_t>(ranges_cm_[i] - 1u);
  for (int r = 0; r < h; ++r) {
    const uint16_t* in = shifted.data() + static_cast<size_t>(r) * w;
    uint16_t* line = across.data() + static_cast<size_t>(r) * w;
    for (int c = 0; c < w; ++c) line[c] = in[c];
    for (int dc = 1; dc <= k; ++dc) {
      for (int c = 0; c < w; ++c) {  // the wrap only at the row's ends
        const int left = c - dc < 0 ? c - dc + w : c - dc, right = c + dc >= w ? c + dc - w : c + dc;
        line[c] = std::min(line[c], std::min(in[left], in[right]));
      }
    }
  }
  for (int r = 0; r < h; ++r) {
    uint16_t* line = out.ranges_cm_.data() + static_cast<size_t>(r) * w;
    const int r0 = std::max(0, r - half_window), r1 = std::min(h - 1, r + half_window);
    std::copy_n(across.data() + static_cast<size_t>(r0) * w, w, line);
    for (int rr = r0 + 1; rr <= r1; ++rr) {
      const uint16_t* other = across.data() + static_cast<size_t>(rr) * w;
      for (int c = 0; c < w; ++c) line[c] = std::min(line[c], other[c]);
    }
    for (int c = 0; c < w; ++c) line[c] = static_cast<uint16_t>(line[c] + 1u);
  }
  return out;
}

}  // namespace riw::slam
