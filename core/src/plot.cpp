#include <riw/core/atomic_file.hpp>
#include <riw/core/plot.hpp>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace riw {

cv::Scalar seriesColor(size_t i) {
  static const cv::Scalar palette[] = {{60, 60, 60},   {200, 90, 20},  {40, 40, 220}, {40, 160, 40},
                                       {170, 60, 170}, {20, 160, 220}, {140, 140, 0}, {100, 100, 230}};
  return palette[i % (sizeof(palette) / sizeof(palette[0]))];
}

namespace {
double niceStep(double range, int target_ticks) {
  const double raw = range / std::max(1, target_ticks);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / mag;
  const double nice = norm < 1.5 ? 1 : norm < 3 ? 2 : norm < 7 ? 5 : 10;
  return nice * mag;
}
std::string tickLabel(double v, double step) {
  char buf[32];
  const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step)));
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}
}  // namespace

cv::Mat renderPlot(const std::vector<PlotSeries>& series, const PlotOptions& opt) {
  cv::Mat img(opt.height, opt.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 80, right = 20, top = 40, bottom = 60;
  const int pw = opt.width - left - right, ph = opt.height - top - bottom;
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  for (const auto& s : series)
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      xmin = std::min(xmin, s.x[i]); xmax = std::max(xmax, s.x[i]);
      ymin = std::min(ymin, s.y[i]); ymax = std::max(ymax, s.y[i]);
    }
  if (!std::isfinite(xmin)) { xmin = 0; xmax = 1; ymin = 0; ymax = 1; }
  if (xmax - xmin < 1e-9) { xmin -= 0.5; xmax += 0.5; }
  if (ymax - ymin < 1e-9) { ymin -= 0.5; ymax += 0.5; }
  if (opt.y_from_zero && ymin > 0) ymin = 0;
  const double padx = 0.04 * (xmax - xmin), pady = 0.06 * (ymax - ymin);
  xmin -= padx; xmax += padx; ymax += pady;
  if (!(opt.y_from_zero && ymin == 0)) ymin -= pady;
  if (opt.equal_aspect) {
    const double sx = (xmax - xmin) / pw, sy = (ymax - ymin) / ph, s = std::max(sx, sy);
    const double cx = 0.5 * (xmin + xmax), cy = 0.5 * (ymin + ymax);
    xmin = cx - 0.5 * s * pw; xmax = cx + 0.5 * s * pw;
    ymin = cy - 0.5 * s * ph; ymax = cy + 0.5 * s * ph;
  }
  auto toPx = [&](double x, double y) {
    return cv::Point(left + static_cast<int>((x - xmin) / (xmax - xmin) * pw),
                     top + ph - static_cast<int>((y - ymin) / (ymax - ymin) * ph));
  };
  const cv::Scalar grid(225, 225, 225), axis(0, 0, 0);
  const auto font = cv::FONT_HERSHEY_SIMPLEX;
  const double xs = niceStep(xmax - xmin, 8), ys = niceStep(ymax - ymin, 8);
  for (double x = std::ceil(xmin / xs) * xs; x <= xmax; x += xs) {
    const cv::Point p = toPx(x, ymin);
    cv::line(img, {p.x, top}, {p.x, top + ph}, grid, 1);
    cv::putText(img, tickLabel(x, xs), {p.x - 15, top + ph + 20}, font, 0.45, axis, 1, cv::LINE_AA);
  }
  for (double y = std::ceil(ymin / ys) * ys; y <= ymax; y += ys) {
    const cv::Point p = toPx(xmin, y);
    cv::line(img, {left, p.y}, {left + pw, p.y}, grid, 1);
    cv::putText(img, tickLabel(y, ys), {5, p.y + 5}, font, 0.45, axis, 1, cv::LINE_AA);
  }
  cv::rectangle(img, {left, top}, {left + pw, top + ph}, axis, 1);
  for (const auto& s : series) {
    std::vector<cv::Point> pts;
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i)
      if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) pts.push_back(toPx(s.x[i], s.y[i]));
    if (s.markers) {
      for (const auto& p : pts) cv::circle(img, p, 3, s.color, cv::FILLED, cv::LINE_AA);
    } else if (pts.size() > 1) {
      cv::polylines(img, pts, false, s.color, s.thickness, cv::LINE_AA);
    }
  }
  cv::putText(img, opt.title, {left, 25}, font, 0.65, axis, 1, cv::LINE_AA);
  cv::putText(img, opt.x_label, {left + pw / 2 - 40, opt.height - 15}, font, 0.5, axis, 1, cv::LINE_AA);
  cv::putText(img, opt.y_label, {5, top - 8}, font, 0.5, axis, 1, cv::LINE_AA);
  int ly = top + 20;
  for (const auto& s : series) {
    if (s.name.empty()) continue;
    cv::line(img, {left + pw - 170, ly - 5}, {left + pw - 140, ly - 5}, s.color, 3);
    cv::putText(img, s.name, {left + pw - 132, ly}, font, 0.5, axis, 1, cv::LINE_AA);
    ly += 22;
  }
  return img;
}

void savePlot(const std::string& path, const std::vector<PlotSeries>& series, const PlotOptions& options) {
  writeImageAtomic(path, renderPlot(series, options));
}

}  // namespace riw
