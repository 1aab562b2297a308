#pragma once
// Ceres autodiff form of the photometric pattern residual of photometric_residual.hpp, the
// same cost alignDirect minimises with its own Gauss-Newton: used to check that solver, and
// for callers that want to add photometric terms to a larger Ceres problem. Include only
// where Ceres is wanted (it pulls in Ceres headers).
#include <riw/core/camera.hpp>
#include <riw/core/se3.hpp>
#include <riw/slam/visual/keyframe_points.hpp>
#include <riw/slam/visual/photometric_residual.hpp>

#include <ceres/autodiff_cost_function.h>
#include <ceres/jet.h>
#include <cmath>
#include <opencv2/core.hpp>

namespace riw::visual {

inline double scalarPart(double x) { return x; }
template <typename T, int N>
double scalarPart(const ceres::Jet<T, N>& x) {
  return x.a;
}

/// Bilinear interpolation of the intensity channel of a CV_32FC3 pyramid level (see
/// ImagePyramid), differentiable in (u, v); the caller keeps (u, v) inside the image.
template <typename T>
T bilinearIntensity(const cv::Mat& level, const T& u, const T& v) {
  const int iu = static_cast<int>(std::floor(scalarPart(u)));
  const int iv = static_cast<int>(std::floor(scalarPart(v)));
  const T du = u - static_cast<double>(iu), dv = v - static_cast<double>(iv);
  const float* r0 = level.ptr<float>(iv) + 3 * iu;
  const float* r1 = level.ptr<float>(iv + 1) + 3 * iu;
  return (1.0 - du) * (1.0 - dv) * static_cast<double>(r0[0]) + du * (1.0 - dv) * static_cast<double>(r0[3]) +
         (1.0 - du) * dv * static_cast<double>(r1[0]) + du * dv * static_cast<double>(r1[3]);
}

/// The 8 pattern residuals of one keyframe point, parameters: T_cur_ref as quaternion
/// [x, y, z, w] (ceres::EigenQuaternionManifold) and translation, and affine (a, b).
struct PhotometricPatternCost {
  PhotometricPatternCost(const cv::Mat& level_image, const PinholeCamera& level_camera, const Eigen::Vector3d& p_ref,
                         const PatternValues& ref)
      : image_(level_image), cam_(level_camera), p_ref_(p_ref), ref_(ref) {}

  template <typename T>
  bool operator()(const T* q, const T* t, const T* ab, T* residuals) const {
    const Eigen::Matrix<T, 3, 1> p_ref = p_ref_.cast<T>();
    const Eigen::Matrix<T, 3, 1> p = transformPoint<T>(q, t, p_ref);
    if (!(scalarPart(p.z()) > 1e-3)) return false;
    const T u = cam_.fx * p.x() / p.z() + cam_.cx;
    const T v = cam_.fy * p.y() / p.z() + cam_.cy;
    const double border = kPatternPadding + 1.0;
    if (!(scalarPart(u) >= border && scalarPart(v) >= border && scalarPart(u) <= image_.cols - 1 - border &&
          scalarPart(v) <= image_.rows - 1 - border))
      return false;
    using std::exp;
    for (int k = 0; k < kPatternSize; ++k) {
      const T i_cur = bilinearIntensity(image_, T(u + static_cast<double>(kPattern[k][0])),
                                        T(v + static_cast<double>(kPattern[k][1])));
      residuals[k] = i_cur - (exp(ab[0]) * static_cast<double>(ref_[k]) + ab[1]);
    }
    return true;
  }

  static ceres::CostFunction* create(const cv::Mat& level_image, const PinholeCamera& level_camera,
                                     const Eigen::Vector3d& p_ref, const PatternValues& ref) {
    return new ceres::AutoDiffCostFunction<PhotometricPatternCost, kPatternSize, 4, 3, 2>(
        new PhotometricPatternCost(level_image, level_camera, p_ref, ref));
  }

 private:
  cv::Mat image_;
  PinholeCamera cam_;
  Eigen::Vector3d p_ref_;
  PatternValues ref_;
};

}  // namespace riw::visual
