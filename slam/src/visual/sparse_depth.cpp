#include <riw/core/error.hpp>
#include <riw/slam/visual/sparse_depth.hpp>


namespace riw::visual {

void SparseDepthConfig::read(ConfigReader& section) {
  section.get("min_depth", min_depth, 0.0, 1000.0).get("max_depth", max_depth, 0.0, 10000.0);
  if (max_depth <= min_depth) throw Error("visual: depth.max_depth must exceed depth.min_depth");
}

cv::Mat projectScanToDepth(const PointCloud& scan, const SE3& T_cam_sensor, const PinholeCamera& camera,
                           const SparseDepthConfig& config) {
  if (camera.width <= 0 || camera.height <= 0) throw Error("visual: sparse depth needs the image size");
  cv::Mat depth(camera.height, camera.width, CV_32F, cv::Scalar(0));
  const Eigen::Matrix3f R = T_cam_sensor.rotation().cast<float>();
  const Eigen::Vector3f t = T_cam_sensor.translation().cast<float>();
  const bool has_dynamic = scan.dynamic.size() == scan.size();
  const float fx = static_cast<float>(camera.fx), fy = static_cast<float>(camera.fy);
  const float cx = static_cast<float>(camera.cx), cy = static_cast<float>(camera.cy);
  const float zmin = static_cast<float>(config.min_depth), zmax = static_cast<float>(config.max_depth);
  for (size_t i = 0; i < scan.size(); ++i) {
    if (has_dynamic && scan.dynamic[i]) continue;
    const Eigen::Vector3f p = R * scan.xyz[i] + t;
    if (!(p.z() >= zmin && p.z() <= zmax)) continue;  // also rejects NaN
    const float u = fx * p.x() / p.z() + cx, v = fy * p.y() / p.z() + cy;
    // Nearest pixel; the range check also rejects NaN / inf before the conversion.
    if (!(u >= -0.5f && v >= -0.5f && u < camera.width - 0.5f && v < camera.height - 0.5f)) continue;
    const int iu = static_cast<int>(u + 0.5f), iv = static_cast<int>(v + 0.5f);
    float& d = depth.at<float>(iv, iu);
    if (d == 0.0f || p.z() < d) d = p.z();
  }
  return depth;
}

cv::Mat projectScanToDepth(const PointCloud& scan, const KittiCalibration& calib, cv::Size image_size,
                           const SparseDepthConfig& config) {
  return projectScanToDepth(scan, calib.T_cam_velo(2), calib.camera(2, image_size.width, image_size.height), config);
}

int countDepthPixels(const cv::Mat& depth) { return cv::countNonZero(depth > 0.0f); }

}  // namespace riw::visual
