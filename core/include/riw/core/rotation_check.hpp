#pragma once
// Checks a rotation block read from a file before SE3::fromMatrix34, which re-orthonormalises
// any 3x3 block (the %e-printed rotations of KITTI files are off by ~1e-7, zeros are not).
#include <Eigen/Core>

#include <string>

namespace riw {

/// Empty when `m` is a rotation within `tolerance` (largest |m m^T - I| entry, det > 0);
/// otherwise what is wrong with it, for an error message.
std::string rotationDefect(const Eigen::Matrix3d& m, double tolerance = 1e-3);

}  // namespace riw
