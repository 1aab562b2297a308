#pragma once
// Selection of the points a keyframe tracks with: LiDAR-projected pixels of high image
// gradient, bucketed over a grid so they spread over the image (DSO, Engel et al. TPAMI 2018,
// Sec. 4.4 selects per block for the same reason), away from depth discontinuities and
// outside an exclusion mask (moving objects).
#include <riw/core/config.hpp>
#include <riw/slam/visual/image_pyramid.hpp>

#include <opencv2/core.hpp>
#include <vector>

namespace riw::visual {

struct PointSelectionConfig {
  int cell_size = 24;            // px, side of a bucket of the grid
  int points_per_cell = 5;       // at most this many points per bucket
  double min_gradient = 6.0;     // |grad I| (central differences, 0..255 scale) to be a candidate
  int min_spacing = 3;           // px (Chebyshev) between two points of one bucket
  int border = 4;                // px kept free at the image border (>= pattern padding + 1)
  int occlusion_radius = 2;      // px: a candidate with a clearly nearer depth this close is
  double occlusion_ratio = 0.1;  //   dropped (nearer by more than this fraction of its depth):
                                 //   LiDAR points seen "through" a foreground edge
  int max_points = 2500;         // total budget (0 = no limit); trimmed rank by rank per bucket

  void read(ConfigReader& section);
};

struct SelectedPoint {
  float u = 0, v = 0;    // level-0 pixel
  float depth = 0;       // m, along the optical axis
  float gradient = 0;    // |grad I| at the pixel
};

/// Candidates are pixels with depth > 0 in `depth` (CV_32F, same size as the image; a sparse
/// LiDAR depth map or a dense one). `exclusion_mask` (CV_8U, empty = none, non-zero = do not
/// sample) rejects a candidate when any pixel of its residual pattern is masked. Per bucket
/// the candidates are taken by decreasing gradient, at least min_spacing apart.
std::vector<SelectedPoint> selectPoints(const ImagePyramid& pyramid, const cv::Mat& depth, const cv::Mat& exclusion_mask,
                                        const PointSelectionConfig& config);

}  // namespace riw::visual
