#include <riw/datasets/synth/scene.hpp>

#include <algorithm>
#include <array>

namespace riw::synth {

SE3 Trajectory::at(double t) const {
  if (poses.empty()) return SE3();
  if (t <= times.front()) return poses.front();
  if (t >= times.back()) return poses.back();
  const size_t i = static_cast<size_t>(std::upper_bound(times.begin(), times.end(), t) - times.begin());
  const double t0 = times[i - 1], t1 = times[i];
  const double s = (t - t0) / (t1 - t0);
  if (s <= 0.0) return poses[i - 1];
  return interpolate(poses[i - 1], poses[i], s);
}

SE3 Scene::cameraPose(size_t i, int cam) const {
  return veloPose(i) * calib.T_cam0_velo.inverse() * calib.T_cam_cam0(cam).inverse();
}

std::vector<SE3> Scene::kittiPoses() const {
  std::vector<SE3> out;
  out.reserve(frames);
  if (frames == 0) return out;
  const SE3 first_inv = cameraPose(0, 0).inverse();
  for (size_t i = 0; i < frames; ++i) out.push_back(first_inv * cameraPose(i, 0));
  return out;
}

KittiCalibration kittiSequence00Calibration() {
  // KITTI odometry sequences 00-02 (drive 2011_10_03), calib.txt, exact digits.
  const std::array<std::array<double, 12>, 4> P = {{
      {7.188560000000e+02, 0, 6.071928000000e+02, 0, 0, 7.188560000000e+02, 1.852157000000e+02, 0, 0, 0, 1, 0},
      {7.188560000000e+02, 0, 6.071928000000e+02, -3.861448000000e+02, 0, 7.188560000000e+02, 1.852157000000e+02, 0,
       0, 0, 1, 0},
      {7.188560000000e+02, 0, 6.071928000000e+02, 4.538225000000e+01, 0, 7.188560000000e+02, 1.852157000000e+02,
       -1.130887000000e-01, 0, 0, 1, 3.779761000000e-03},
      {7.188560000000e+02, 0, 6.071928000000e+02, -3.372877000000e+02, 0, 7.188560000000e+02, 1.852157000000e+02,
       2.369057000000e+00, 0, 0, 1, 4.915215000000e-03},
  }};
  const std::array<double, 12> Tr = {4.276802385584e-04,  -9.999672484946e-01, -8.084491683471e-03, -1.198459927713e-02,
                                     -7.210626507497e-03, 8.081198471645e-03,  -9.999413164504e-01, -5.403984729748e-02,
                                     9.999738645903e-01,  4.859485810390e-04,  -7.206933692422e-03, -2.921968648686e-01};
  KittiCalibration c;
  for (int i = 0; i < 4; ++i)
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 4; ++k) c.P[i](r, k) = P[i][r * 4 + k];
  c.T_cam0_velo = SE3::fromKitti(Tr);
  return c;
}

}  // namespace riw::synth
