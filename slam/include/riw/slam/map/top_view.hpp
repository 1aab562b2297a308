#pragma once
// Top-view raster of a point map: map points shaded by height, removed points drawn on top in
// another colour, with a scale bar and a legend.
#include <riw/core/point_cloud.hpp>

#include <opencv2/core.hpp>

#include <string>

namespace riw {
class ConfigReader;
}

namespace riw::slam {

struct TopViewConfig {
  std::string up_axis = "-y";  // world up: "-y" for KITTI camera-0 worlds, "z" for velodyne worlds
  double pixel_size = 0.1;     // m per pixel (grown when the map would exceed max_side)
  int max_side = 2400;         // px
  int margin = 40;             // px

  /// Keys: up_axis (x|y|z|-x|-y|-z), pixel_size, max_side, margin.
  void read(ConfigReader& section);
};

/// BGR image of the map (grey-blue by height) with `removed` in red. Empty input -> a small
/// blank image with the legend.
cv::Mat renderTopView(const PointCloud& map, const PointCloud& removed, const TopViewConfig& config = {});

}  // namespace riw::slam
