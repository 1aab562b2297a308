#pragma once
// The points a keyframe is tracked with: 3D positions in the keyframe's camera frame and the
// keyframe's intensities of every residual-pattern pixel at every pyramid level.
#include <riw/slam/visual/image_pyramid.hpp>
#include <riw/slam/visual/photometric_residual.hpp>
#include <riw/slam/visual/point_selection.hpp>

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace riw::visual {

using PatternValues = std::array<float, kPatternSize>;

struct KeyframePoints {
  std::vector<Eigen::Vector3f> xyz;  // keyframe camera frame, m
  std::vector<Eigen::Vector2f> uv;   // level-0 pixels
  /// ref[l][i][k]: keyframe intensity of pattern pixel k of point i at pyramid level l.
  std::vector<std::vector<PatternValues>> ref;
  /// valid[l][i]: the whole pattern of point i lies inside level l.
  std::vector<std::vector<uint8_t>> valid;

  size_t size() const { return xyz.size(); }
  int levels() const { return static_cast<int>(ref.size()); }
};

/// Back-projects the selected points with the level-0 `camera` and samples the reference
/// pattern at every level of `pyramid` (the keyframe's own pyramid).
KeyframePoints makeKeyframePoints(const ImagePyramid& pyramid, const PinholeCamera& camera,
                                  const std::vector<SelectedPoint>& points);

}  // namespace riw::visual
