#pragma once
// A small ray-cast scene for the visual-odometry tests: a corridor of textured planes (ground,
// walls, back wall) and a textured box, rendered with a pinhole camera at a given pose. The
// texture is smooth multi-octave value noise on each surface's own 2D coordinates, so image
// gradients are well defined, and the depth of every pixel is exact.
#include <riw/core/camera.hpp>
#include <riw/core/se3.hpp>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace riw::visual::scene {

inline PinholeCamera testCamera() {
  PinholeCamera c;
  c.fx = c.fy = 420.0;
  c.cx = 319.5;
  c.cy = 199.5;
  c.width = 640;
  c.height = 400;
  return c;
}

inline double hash01(int x, int y, int seed) {
  uint32_t h = static_cast<uint32_t>(x) * 374761393u + static_cast<uint32_t>(y) * 668265263u +
               static_cast<uint32_t>(seed) * 2246822519u;
  h = (h ^ (h >> 13)) * 1274126177u;
  h ^= h >> 16;
  return static_cast<double>(h & 0xFFFFFFu) / static_cast<double>(0xFFFFFFu);
}

/// Smooth value noise in [0, 1] with a C1 (smoothstep) interpolation of a hashed lattice.
inline double valueNoise(double x, double y, int seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
  const double tx = x - fx, ty = y - fy;
  const double sx = tx * tx * (3 - 2 * tx), sy = ty * ty * (3 - 2 * ty);
  const double a = hash01(ix, iy, seed), b = hash01(ix + 1, iy, seed);
  const double c = hash01(ix, iy + 1, seed), d = hash01(ix + 1, iy + 1, seed);
  return (a * (1 - sx) + b * sx) * (1 - sy) + (c * (1 - sx) + d * sx) * sy;
}

/// Texture value (0..255) at surface coordinates (s, t) in metres; `octaves` sets how fine.
inline double texture(double s, double t, int seed, int octaves = 4) {
  double v = 0, amp = 1, sum = 0, freq = 1.6;
  for (int o = 0; o < octaves; ++o) {
    v += amp * valueNoise(s * freq, t * freq, seed * 7 + o);
    sum += amp;
    amp *= 0.6;
    freq *= 2.1;
  }
  return 25.0 + 205.0 * v / sum;
}

struct Hit {
  double t = std::numeric_limits<double>::infinity();
  double value = 0;
  int surface = -1;  // which plane or box face
};

/// Ray (origin o, direction d) against the scene; t is the ray parameter.
inline Hit castRay(const Eigen::Vector3d& o, const Eigen::Vector3d& d, int octaves = 4) {
  Hit best;
  auto plane = [&](int axis, double pos, int seed, int s_axis, int t_axis) {
    if (std::abs(d[axis]) < 1e-12) return;
    const double t = (pos - o[axis]) / d[axis];
    if (t <= 1e-6 || t >= best.t) return;
    const Eigen::Vector3d p = o + t * d;
    best.t = t;
    best.value = texture(p[s_axis], p[t_axis], seed, octaves);
    best.surface = seed;
  };
  plane(1, 1.6, 1, 0, 2);    // ground, y down
  plane(1, -4.0, 2, 0, 2);   // ceiling
  plane(0, -4.5, 3, 2, 1);   // left wall
  plane(0, 5.0, 4, 2, 1);    // right wall
  plane(2, 16.0, 5, 0, 1);   // back wall
  // Box [lo, hi] by the slab method; each face is textured in its own plane coordinates.
  const Eigen::Vector3d lo(-1.0, -0.6, 6.0), hi(1.2, 1.6, 7.5);
  double tmin = 1e-6, tmax = best.t;
  int face_axis = -1;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (o[a] < lo[a] || o[a] > hi[a]) return best;
      continue;
    }
    double t0 = (lo[a] - o[a]) / d[a], t1 = (hi[a] - o[a]) / d[a];
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > tmin) {
      tmin = t0;
      face_axis = a;
    }
    tmax = std::min(tmax, t1);
    if (tmin > tmax) return best;
  }
  if (face_axis >= 0 && tmin < best.t) {
    const Eigen::Vector3d p = o + tmin * d;
    const int s_axis = face_axis == 0 ? 2 : 0, t_axis = face_axis == 1 ? 2 : 1;
    best.t = tmin;
    best.value = texture(p[s_axis] * 1.3, p[t_axis] * 1.3, 10 + face_axis, octaves);
    best.surface = 10 + face_axis;
  }
  return best;
}

struct Rendered {
  cv::Mat image;    // CV_32F, 0..255
  cv::Mat depth;    // CV_32F, z-depth of the pixel centre's ray
  cv::Mat surface;  // CV_8U, id of the surface the pixel centre sees
};

/// CV_8U mask, 255 within `radius` px (Chebyshev) of a change of surface (silhouettes, seams).
inline cv::Mat surfaceBoundaries(const cv::Mat& surface, int radius) {
  cv::Mat edges(surface.size(), CV_8U, cv::Scalar(0));
  for (int v = 0; v < surface.rows; ++v)
    for (int u = 0; u < surface.cols; ++u) {
      const uint8_t id = surface.at<uint8_t>(v, u);
      if ((u + 1 < surface.cols && surface.at<uint8_t>(v, u + 1) != id) ||
          (v + 1 < surface.rows && surface.at<uint8_t>(v + 1, u) != id))
        edges.at<uint8_t>(v, u) = 255;
    }
  cv::Mat out;
  cv::dilate(edges, out, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * radius + 2, 2 * radius + 2)));
  return out;
}

/// Renders at camera pose T_world_cam with `ss` x `ss` supersampling (anti-aliasing).
inline Rendered render(const SE3& T_world_cam, const PinholeCamera& cam = testCamera(), int ss = 2, int octaves = 4) {
  Rendered r;
  r.image.create(cam.height, cam.width, CV_32F);
  r.depth.create(cam.height, cam.width, CV_32F);
  r.surface.create(cam.height, cam.width, CV_8U);
  const Eigen::Matrix3d R = T_world_cam.rotation();
  const Eigen::Vector3d o = T_world_cam.translation();
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      double acc = 0;
      for (int a = 0; a < ss; ++a)
        for (int b = 0; b < ss; ++b) {
          const double su = u + (a + 0.5) / ss - 0.5, sv = v + (b + 0.5) / ss - 0.5;
          const Eigen::Vector3d dc((su - cam.cx) / cam.fx, (sv - cam.cy) / cam.fy, 1.0);
          acc += castRay(o, R * dc, octaves).value;
        }
      r.image.at<float>(v, u) = static_cast<float>(acc / (ss * ss));
      const Eigen::Vector3d dc((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
      const Hit centre = castRay(o, R * dc);
      r.depth.at<float>(v, u) = static_cast<float>(centre.t);  // z-depth: dc.z = 1
      r.surface.at<uint8_t>(v, u) = static_cast<uint8_t>(centre.surface + 1);
    }
  return r;
}

/// Keeps the depth of every `row_step`-th row only (a LiDAR-like sparse depth map).
inline cv::Mat sparsifyRows(const cv::Mat& depth, int row_step) {
  cv::Mat out(depth.size(), CV_32F, cv::Scalar(0));
  for (int v = 0; v < depth.rows; v += row_step) depth.row(v).copyTo(out.row(v));
  return out;
}

/// Relative motion error: translation (m) and rotation (deg) of estimate^-1 * truth.
struct PoseError {
  double translation = 0, rotation_deg = 0;
};
inline PoseError poseError(const SE3& estimate, const SE3& truth) {
  const SE3 e = estimate.inverse() * truth;
  return {e.translation().norm(), rotationAngle(e.rotation()) * 180.0 / M_PI};
}

}  // namespace riw::visual::scene
