#pragma once
// Grey-value image pyramid for direct alignment: each level stores, per pixel, the intensity
// and its central-difference gradient interleaved (I, dI/du, dI/dv) as CV_32FC3, so one
// bilinear lookup yields all three, as in DSO (Engel et al., "Direct Sparse Odometry",
// TPAMI 2018, Sec. 2.1/4.1).
#include <riw/core/camera.hpp>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

namespace riw::visual {

/// Converts a BGR / BGRA / grey 8-bit or float image to a single-channel float image with
/// values on the 0..255 scale. Throws riw::Error on an empty or unsupported image.
cv::Mat toGrayFloat(const cv::Mat& image);

/// Intrinsics of pyramid level `level` (level 0 = full resolution). Level l halves the image;
/// the pixel centre convention u_l = (u_0 + 0.5) / 2^l - 0.5 gives cx_l = (cx + 0.5)/2^l - 0.5.
PinholeCamera levelCamera(const PinholeCamera& camera, int level);

class ImagePyramid {
 public:
  ImagePyramid() = default;
  /// Builds `levels` levels from an image (any type toGrayFloat accepts). Each coarser level
  /// averages 2x2 blocks of the finer one (odd trailing rows/columns are dropped).
  ImagePyramid(const cv::Mat& image, int levels);
  /// Rebuilds in place, reusing the buffers when the size is unchanged (per-frame use).
  void assign(const cv::Mat& image, int levels);

  int levels() const { return static_cast<int>(levels_.size()); }
  bool empty() const { return levels_.empty(); }
  /// CV_32FC3 (I, gu, gv) of level l.
  const cv::Mat& level(int l) const { return levels_[l]; }
  int width(int l) const { return levels_[l].cols; }
  int height(int l) const { return levels_[l].rows; }

  /// True when (u, v) is at least `border` pixels inside level l (bilinear lookups need 1).
  bool inside(int l, float u, float v, float border = 1.0f) const {
    return u >= border && v >= border && u <= levels_[l].cols - 1 - border && v <= levels_[l].rows - 1 - border;
  }
  /// Bilinear lookup of (I, gu, gv) at sub-pixel (u, v); the caller checks inside() first.
  Eigen::Vector3f sample(int l, float u, float v) const {
    const int iu = static_cast<int>(u), iv = static_cast<int>(v);
    const float du = u - static_cast<float>(iu), dv = v - static_cast<float>(iv);
    const cv::Mat& m = levels_[l];
    const float* p0 = m.ptr<float>(iv) + 3 * iu;
    const float* p1 = m.ptr<float>(iv + 1) + 3 * iu;
    const float w00 = (1 - du) * (1 - dv), w01 = du * (1 - dv), w10 = (1 - du) * dv, w11 = du * dv;
    return {w00 * p0[0] + w01 * p0[3] + w10 * p1[0] + w11 * p1[3],
            w00 * p0[1] + w01 * p0[4] + w10 * p1[1] + w11 * p1[4],
            w00 * p0[2] + w01 * p0[5] + w10 * p1[2] + w11 * p1[5]};
  }
  /// Intensity at integer pixel (u, v).
  float intensity(int l, int u, int v) const { return levels_[l].ptr<float>(v)[3 * u]; }
  /// Squared gradient magnitude at integer pixel (u, v).
  float gradientSquared(int l, int u, int v) const {
    const float* p = levels_[l].ptr<float>(v) + 3 * u;
    return p[1] * p[1] + p[2] * p[2];
  }

 private:
  std::vector<cv::Mat> levels_;
  cv::Mat gray_[2];  // scratch: grey level l and l + 1
  cv::Mat gray8_;    // scratch: 8-bit grey of a colour input
};

}  // namespace riw::visual
