#pragma once
// Overlay of instance masks on a camera image, for looking at what a segmenter found.
#include <riw/segmentation/kitti_point_metrics.hpp>

#include <opencv2/core.hpp>

#include <vector>

namespace riw::app {

/// The BGR image with every instance of `ids` (CV_16UC1, 0 = static, same size) tinted in its own
/// colour (blended with weight `alpha`) and its inner boundary drawn in that colour; neighbouring
/// instances keep the boundary between them. Empty ids: a copy of the image.
cv::Mat renderInstanceOverlay(const cv::Mat& bgr, const cv::Mat& ids, double alpha = 0.45);

/// renderInstanceOverlay with the labelled scan points drawn on it: moving points green, static
/// points inside a mask red (the point precision's losses); static points outside every mask are
/// not drawn.
cv::Mat renderLabelledPointOverlay(const cv::Mat& bgr, const cv::Mat& ids, const std::vector<ProjectedLabel>& points);

/// A distinct, saturated colour per instance id (golden-angle hues).
cv::Vec3b instanceColour(uint16_t id);

}  // namespace riw::app
