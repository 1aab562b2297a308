#pragma once
// Moving a scan into the world frame.
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>

namespace riw::slam {

/// T * p for every finite point (non-finite ones are dropped); intensity, labels and dynamic
/// flags travel with their points.
PointCloud transformCloud(const PointCloud& cloud, const SE3& T);

}  // namespace riw::slam
