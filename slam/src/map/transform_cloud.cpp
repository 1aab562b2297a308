#include <riw/slam/map/transform_cloud.hpp>

namespace riw::slam {

PointCloud transformCloud(const PointCloud& cloud, const SE3& T) {
  const Eigen::Matrix3f R = T.rotation().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  const bool labels = cloud.hasLabels();
  const bool dynamic = !cloud.dynamic.empty() && cloud.dynamic.size() == cloud.size();
  PointCloud out;
  out.reserve(cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) {
    if (!cloud.xyz[i].allFinite()) continue;
    out.push(R * cloud.xyz[i] + t, i < cloud.intensity.size() ? cloud.intensity[i] : 0.f);
    if (labels) out.label.push_back(cloud.label[i]);
    if (dynamic) out.dynamic.push_back(cloud.dynamic[i]);
  }
  return out;
}

}  // namespace riw::slam
