#include <riw/core/point_cloud.hpp>

#include <opencv2/imgproc.hpp>

#include <algorithm>

namespace riw {

void PointCloud::reserve(size_t n) {
  xyz.reserve(n);
  intensity.reserve(n);
}

void PointCloud::clear() {
  xyz.clear();
  intensity.clear();
  label.clear();
  dynamic.clear();
}

void PointCloud::push(const PointCloud& other, size_t i) {
  const bool take_labels = other.hasLabels() && (label.size() == xyz.size());
  const bool take_dynamic = other.dynamic.size() == other.xyz.size() && !other.dynamic.empty() &&
                            dynamic.size() == xyz.size();
  xyz.push_back(other.xyz[i]);
  intensity.push_back(i < other.intensity.size() ? other.intensity[i] : 0.f);
  if (take_labels) label.push_back(other.label[i]);
  if (take_dynamic) dynamic.push_back(other.dynamic[i]);
}

void PointCloud::push(const Eigen::Vector3f& p, float reflectance) {
  xyz.push_back(p);
  intensity.push_back(reflectance);
}

bool InstanceMasks::hasMovingPoints() const {
  return std::any_of(moving_points.begin(), moving_points.end(), [](uint8_t f) { return f != 0; });
}

cv::Mat InstanceMasks::binary(int dilate_radius) const {
  if (ids.empty()) return {};
  cv::Mat mask = ids > 0;
  if (dilate_radius > 0) {
    const cv::Mat kernel = cv::getStructuringElement(
        cv::MORPH_ELLIPSE, cv::Size(2 * dilate_radius + 1, 2 * dilate_radius + 1));
    cv::dilate(mask, mask, kernel);
  }
  return mask;
}

}  // namespace riw
