#pragma once
// Ground classification of a LiDAR scan in the sensor frame (z up) by a grid of local minimum
// heights: the ground height of a cell is the lowest point within `window_cells` cells around
// it (so the roof of a car, whose cell never sees the road, still gets the road's height from
// its neighbours), and a point is ground when it lies within `height_threshold` above that.
#include <riw/core/point_cloud.hpp>

#include <cstdint>
#include <vector>

namespace riw {
class ConfigReader;
}

namespace riw::slam {

struct GroundConfig {
  double cell_size = 1.0;         // m, xy grid cell
  int window_cells = 2;           // neighbourhood radius (cells) of the local ground height
  double height_threshold = 0.25; // m above the local ground still counted as ground
  double max_ground_z = -1.0;     // sensor-frame z above which no local ground is accepted
                                  // (KITTI's HDL-64E sits 1.73 m above the road)
  double max_range = 100.0;       // m; points farther in xy are never ground

  /// Keys: cell_size, window_cells, height_threshold, max_ground_z, max_range.
  void read(ConfigReader& section);
};

/// One flag per point (1 = ground). Non-finite points are not ground.
std::vector<uint8_t> classifyGround(const PointCloud& scan, const GroundConfig& config);

}  // namespace riw::slam
