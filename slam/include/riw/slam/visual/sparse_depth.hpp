#pragma once
// Sparse depth from LiDAR: project the scan into the camera image and keep, per pixel, the
// nearest depth (a z-buffer). Depth is along the optical axis, in metres; 0 = no point.
#include <riw/core/camera.hpp>
#include <riw/core/config.hpp>
#include <riw/core/point_cloud.hpp>

#include <opencv2/core.hpp>

namespace riw::visual {

struct SparseDepthConfig {
  double min_depth = 1.0;   // m; closer points are the ego vehicle or noise
  double max_depth = 80.0;  // m; the HDL-64E's useful range

  void read(ConfigReader& section);
};

/// Projects `scan` (sensor frame) with T_cam_sensor and the pinhole `camera` (its width and
/// height give the image size, must be > 0) into a CV_32F depth map. Points flagged in
/// scan.dynamic are skipped, non-finite points are ignored.
cv::Mat projectScanToDepth(const PointCloud& scan, const SE3& T_cam_sensor, const PinholeCamera& camera,
                           const SparseDepthConfig& config = {});

/// KITTI convenience: image_2 (colour left) of the calibration, whose P2 carries a baseline
/// offset: uses T_cam_velo(2) and camera(2) with the given image size.
cv::Mat projectScanToDepth(const PointCloud& scan, const KittiCalibration& calib, cv::Size image_size,
                           const SparseDepthConfig& config = {});

/// Number of pixels with depth.
int countDepthPixels(const cv::Mat& depth);

}  // namespace riw::visual
