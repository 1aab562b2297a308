#include <riw/core/config.hpp>
#include <riw/core/error.hpp>
#include <riw/slam/map/top_view.hpp>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace riw::slam {

void TopViewConfig::read(ConfigReader& section) {
  section.getChoice("up_axis", up_axis, {"x", "y", "z", "-x", "-y", "-z"}).get("pixel_size", pixel_size, 1e-3, 100.0).get("max_side", max_side, 64, 20000).get("margin", margin, 0, 1000);
}

namespace {
// Returns (horizontal a, horizontal b, up) axis indices and the sign of up.
void axesFor(const std::string& up, int& a, int& b, int& u, float& sign) {
  const bool neg = !up.empty() && up[0] == '-';
  const std::string axis = neg ? up.substr(1) : up;
  if (axis != "x" && axis != "y" && axis != "z") throw Error("top view: up_axis must be x, y, z, -x, -y or -z, got '" + up + "'");
  u = axis[0] - 'x';
  sign = neg ? -1.f : 1.f;
  // Right-handed horizontal pair viewed from above: (a, b) with a x b = up.
  a = (u + 1) % 3;
  b = (u + 2) % 3;
  if (neg) std::swap(a, b);
}
}  // namespace

cv::Mat renderTopView(const PointCloud& map, const PointCloud& removed, const TopViewConfig& config) {
  int a = 0, b = 1, u = 2;
  float sign = 1;
  axesFor(config.up_axis, a, b, u, sign);
  float lo_a = std::numeric_limits<float>::max(), lo_b = lo_a, hi_a = -lo_a, hi_b = -lo_a;
  auto extend = [&](const PointCloud& c) {
    for (const Eigen::Vector3f& p : c.xyz) {
      if (!p.allFinite()) continue;
      lo_a = std::min(lo_a, p[a]), hi_a = std::max(hi_a, p[a]);
      lo_b = std::min(lo_b, p[b]), hi_b = std::max(hi_b, p[b]);
    }
  };
  extend(map);
  extend(removed);
  if (lo_a > hi_a) lo_a = lo_b = 0, hi_a = hi_b = 1;
  const double span = std::max(hi_a - lo_a, hi_b - lo_b);
  const double px = std::max(config.pixel_size, span / std::max(1, config.max_side - 2 * config.margin));
  const int w = static_cast<int>((hi_a - lo_a) / px) + 2 * config.margin + 1;
  const int h = static_cast<int>((hi_b - lo_b) / px) + 2 * config.margin + 1 + 30;
  cv::Mat image(std::max(h, 120), std::max(w, 320), CV_8UC3, cv::Scalar(30, 30, 30));
  auto pixel = [&](const Eigen::Vector3f& p, int& x, int& y) {
    x = config.margin + static_cast<int>((p[a] - lo_a) / px);
    y = image.rows - 30 - config.margin - static_cast<int>((p[b] - lo_b) / px);  // b points up in the image
    return x >= 0 && y >= 0 && x < image.cols && y < image.rows;
  };
  // Map points: lowest first so higher structure stays visible; shade grey-blue by height.
  std::vector<size_t> order(map.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t i, size_t j) { return sign * map.xyz[i][u] < sign * map.xyz[j][u]; });
  // Shade between the 2nd and 98th height percentiles so a few tall trees do not wash it out.
  float shade_lo = 0.f, range_u = 1.f;
  if (!order.empty()) {
    shade_lo = sign * map.xyz[order[order.size() / 50]][u];
    range_u = std::max(0.5f, sign * map.xyz[order[order.size() - 1 - order.size() / 50]][u] - shade_lo);
  }
  for (size_t i : order) {
    int x, y;
    if (!map.xyz[i].allFinite() || !pixel(map.xyz[i], x, y)) continue;
    const float t = std::clamp((sign * map.xyz[i][u] - shade_lo) / range_u, 0.f, 1.f);
    image.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uint8_t>(110 + 145 * t), static_cast<uint8_t>(70 + 170 * t),
                                          static_cast<uint8_t>(40 + 200 * t));
  }
  for (const Eigen::Vector3f& p : removed.xyz) {
    int x, y;
    if (p.allFinite() && pixel(p, x, y)) cv::circle(image, {x, y}, 1, cv::Scalar(40, 40, 240), cv::FILLED);
  }
  // Legend and scale bar.
  const int base = image.rows - 10;
  cv::putText(image, "map " + std::to_string(map.size()) + " pts", {10, base}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(230, 200, 170), 1, cv::LINE_AA);
  cv::putText(image, "removed " + std::to_string(removed.size()) + " pts", {170, base}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(40, 40, 240), 1, cv::LINE_AA);
  double bar_m = 1;
  while (bar_m / px < 60) bar_m *= 10;
  const int bar_px = static_cast<int>(bar_m / px);
  if (image.cols - 10 - bar_px > 350) {
    cv::line(image, {image.cols - 10 - bar_px, base - 4}, {image.cols - 10, base - 4}, cv::Scalar(240, 240, 240), 2);
    cv::putText(image, std::to_string(static_cast<int>(bar_m)) + " m", {image.cols - 10 - bar_px, base - 10},
                cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(240, 240, 240), 1, cv::LINE_AA);
  }
  return image;
}

}  // namespace riw::slam
