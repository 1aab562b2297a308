#pragma once
// Small line/scatter plots rendered with OpenCV into PNGs (trajectories, error curves).
#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace riw {

struct PlotSeries {
  std::string name;
  std::vector<double> x, y;
  cv::Scalar color = cv::Scalar(200, 80, 30);  // BGR
  int thickness = 2;
  bool markers = false;  // draw points instead of a polyline
};

struct PlotOptions {
  std::string title, x_label, y_label;
  int width = 900, height = 700;
  bool equal_aspect = false;  // same metres per pixel on both axes (top views)
  bool y_from_zero = false;   // y axis starts at 0 (error plots, as the KITTI devkit's)
};

/// Renders the series with axes, ticks, labels and a legend; returns a CV_8UC3 image.
cv::Mat renderPlot(const std::vector<PlotSeries>& series, const PlotOptions& options);
/// Renders and writes atomically.
void savePlot(const std::string& path, const std::vector<PlotSeries>& series, const PlotOptions& options);
/// A distinct colour for series i.
cv::Scalar seriesColor(size_t i);

}  // namespace riw
