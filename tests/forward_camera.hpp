#pragma once
// A pinhole camera at the LiDAR looking along its x axis, for tests on constructed scans: every
// KITTI camera gets P = [f 0 cx 0; 0 f cy 0; 0 0 1 0] and T_cam0_velo is the axis swap alone.
#include <riw/core/camera.hpp>

namespace riw::test {

inline KittiCalibration forwardCamera(double f, double cx, double cy) {
  KittiCalibration c;
  Matrix34d P;
  P << f, 0, cx, 0, 0, f, cy, 0, 0, 0, 1, 0;
  for (auto& p : c.P) p = P;
  Eigen::Matrix3d R;  // velodyne (x forward, y left, z up) -> camera (x right, y down, z forward)
  R << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  c.T_cam0_velo = SE3(R, Eigen::Vector3d::Zero());
  return c;
}

}  // namespace riw::test
