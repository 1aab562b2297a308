// Uses the installed headers and libraries the way a downstream project would.
#include <riw/core/se3.hpp>
#include <riw/datasets/kitti_io.hpp>
#include <riw/slam/version.hpp>

#include <cstdio>
#include <cstring>

int main() {
  riw::Vector6d xi;
  xi << 1.0, -2.0, 0.5, 0.1, -0.2, 0.3;
  const riw::SE3 T = riw::SE3::exp(xi);
  const double err = (T.log() - xi).norm() + ((T * T.inverse()).matrix() - Eigen::Matrix4d::Identity()).norm();
  if (err > 1e-9) {
    std::printf("SE3 round trip failed: %g\n", err);
    return 1;
  }
  if (riw::kitti::frameName(42) != "000042") return 1;
  if (std::strlen(riw::slam::version()) == 0) return 1;
  std::printf("riwslam %s: SE3 exp/log round trip ok (error %.1e)\n", riw::slam::version(), err);
  return 0;
}
