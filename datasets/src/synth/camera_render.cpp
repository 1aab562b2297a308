// Camera: one primary ray per pixel through the pixel centre (u, v integer, matching
// K * p projection), Lambertian sun + hemispherical ambient + Blinn-Phong highlights, hard
// shadows from shadow rays, procedural textures with a footprint-based level of detail,
// and the per-pixel ground truth (range, depth, class, instance, moving id, material, normal).
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include <riw/datasets/synth/sky.hpp>

#include "embree_scene.hpp"
#include "material_shading.hpp"
#include "random.hpp"
#include "texture.hpp"

namespace riw::synth {

CameraFrame SceneRenderer::renderCamera(size_t frame, const Lighting& lighting, const CameraRenderOptions& options) {
  const Scene& s = impl_->scene;
  setTime(s.frameTime(frame));
  const int W = s.image_width, H = s.image_height;
  const int w = options.width > 0 ? options.width : W, h = options.height > 0 ? options.height : H;
  PinholeCamera cam = s.calib.camera(options.camera, w, h);
  if (w != W || h != H) {  // reduced resolution: scale the intrinsics
    const double sx = static_cast<double>(w) / W, sy = static_cast<double>(h) / H;
    cam.fx *= sx;
    cam.cx = (cam.cx + 0.5) * sx - 0.5;
    cam.fy *= sy;
    cam.cy = (cam.cy + 0.5) * sy - 0.5;
  }
  return renderCameraAt(s.cameraPose(frame, options.camera), cam, lighting, options,
                        hash3(options.noise_seed, 0xCA3E7Aull, frame));
}

CameraFrame SceneRenderer::renderCameraAt(const SE3& T_world_cam, const PinholeCamera& cam, const Lighting& lighting,
                                          const CameraRenderOptions& options, uint64_t noise_seed) {
  const Impl& im = *impl_;
  const Scene& scene = im.scene;
  const int w = cam.width, h = cam.height;
  CameraFrame out;
  out.linear_rgb.create(h, w, CV_32FC3);
  out.range.create(h, w, CV_32F);
  out.depth.create(h, w, CV_32F);
  out.semantic.create(h, w, CV_16U);
  out.instance.create(h, w, CV_16U);
  out.moving_id.create(h, w, CV_16U);
  out.material.create(h, w, CV_16U);
  out.sun_visible.create(h, w, CV_8U);
  if (options.compute_normals) out.normal.create(h, w, CV_32FC3);
  out.sun_direction = lighting.sun_direction.normalized();
  out.exposure = lighting.exposure;
  out.T_world_cam = T_world_cam;
  out.time = im.time;
  const Eigen::Matrix3f R = T_world_cam.rotation().cast<float>();
  const Eigen::Vector3f org = T_world_cam.translation().cast<float>();
  const Eigen::Vector3f Ldir = out.sun_direction;
  const float fx = static_cast<float>(cam.fx), fy = static_cast<float>(cam.fy);
  const float cx = static_cast<float>(cam.cx), cy = static_cast<float>(cam.cy);
  const float inf = std::numeric_limits<float>::infinity();
  const bool sun_on = lighting.sun_color.maxCoeff() > 0;

  // 4x4 pixel tiles traced as one 16-ray packet, then shaded; shadow rays as a second packet.
  const int tiles_x = (w + 3) / 4, tiles_y = (h + 3) / 4;
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles_y, 1), [&](const tbb::blocked_range<int>& trows) {
    Eigen::Vector3f dirs[16], sorg[16], normals[16], albedo[16];
    float inv_norms[16], spec_w[16], shin[16], ndl[16];
    int valid[16], svalid[16], us[16], vs[16];
    RayHit hits[16];
    bool blocked[16];
    for (int ty = trows.begin(); ty < trows.end(); ++ty) {
      for (int tx = 0; tx < tiles_x; ++tx) {
        for (int k = 0; k < 16; ++k) {
          const int u = tx * 4 + (k & 3), v = ty * 4 + (k >> 2);
          us[k] = u;
          vs[k] = v;
          valid[k] = (u < w && v < h) ? 1 : 0;
          const Eigen::Vector3f d_cam((static_cast<float>(u) - cx) / fx, (static_cast<float>(v) - cy) / fy, 1.0f);
          inv_norms[k] = 1.0f / d_cam.norm();
          dirs[k] = (R * d_cam) * inv_norms[k];
        }
        im.intersect16(org, dirs, valid, 0.05f, 1e5f, hits);
        bool any_shadow = false;
        for (int k = 0; k < 16; ++k) {
          svalid[k] = 0;
          if (!valid[k] || !hits[k].hit()) continue;
          const RayHit& hit = hits[k];
          const SceneObject& o = scene.objects[static_cast<size_t>(hit.object)];
          const Material& m = scene.materials[im.materialOf(hit)];
          Eigen::Vector3f n = im.worldNormal(hit);
          float ndv = n.dot(dirs[k]);
          if (ndv > 0) n = -n, ndv = -ndv;
          const Eigen::Vector3f p = org + hit.t * dirs[k];
          const Eigen::Matrix3f& Ro = im.object_R[static_cast<size_t>(hit.object)];
          const Eigen::Vector3f p_obj = Ro.transpose() * (p - im.object_t[static_cast<size_t>(hit.object)]);
          const Eigen::Vector3f n_obj = Ro.transpose() * n;
          const float footprint = hit.t * inv_norms[k] / fx / std::max(-ndv, 0.15f);
          albedo[k] = textureAlbedo(m, m.tintable ? o.tint : m.albedo, p_obj, n_obj, footprint);
          spec_w[k] = m.specular;
          shin[k] = m.shininess;
          if (m.is_road && lighting.road_wetness > 0) {
            albedo[k] *= 1.0f - 0.45f * lighting.road_wetness;
            spec_w[k] += 0.8f * lighting.road_wetness;
            shin[k] = std::max(shin[k], 60.0f);
          }
          normals[k] = im.shadingNormal(hit, n, dirs[k]);  // smooth where the mesh has vertex normals
          ndl[k] = normals[k].dot(Ldir);
          if (ndl[k] > 0 && sun_on && lighting.shadows) {
            sorg[k] = p + 0.01f * n;
            svalid[k] = 1;
            any_shadow = true;
          }
        }
        if (any_shadow) im.occluded16(sorg, Ldir, svalid, 2000.0f, blocked);
        for (int k = 0; k < 16; ++k) {
          if (!valid[k]) continue;
          const int u = us[k], v = vs[k];
          const RayHit& hit = hits[k];
          const Eigen::Vector3f& dir = dirs[k];
          Eigen::Vector3f color;
          if (!hit.hit()) {
            color = skyRadiance(lighting, dir);
            out.range.at<float>(v, u) = out.depth.at<float>(v, u) = inf;
            out.semantic.at<uint16_t>(v, u) = out.instance.at<uint16_t>(v, u) = out.moving_id.at<uint16_t>(v, u) = 0;
            out.material.at<uint16_t>(v, u) = CameraFrame::kNoMaterial;
            out.sun_visible.at<uint8_t>(v, u) = 0;
            if (options.compute_normals) out.normal.at<cv::Vec3f>(v, u) = cv::Vec3f(0, 0, 0);
          } else {
            const SceneObject& o = scene.objects[static_cast<size_t>(hit.object)];
            const Eigen::Vector3f& n = normals[k];
            const bool lit = ndl[k] > 0 && sun_on && !(svalid[k] && blocked[k]);
            const Eigen::Vector3f ambient = lighting.ambient * (0.55f + 0.45f * n.z());
            color = albedo[k].cwiseProduct(ambient);
            if (lit) color += albedo[k].cwiseProduct(lighting.sun_color) * ndl[k];
            const Material& m = scene.materials[im.materialOf(hit)];
            if (spec_w[k] > 0 || m.clearcoat > 0)  // highlights and reflections (material_shading.hpp)
              color += specularRadiance(m, albedo[k], {n, dir, Ldir, lit, spec_w[k], shin[k]}, lighting);
            out.range.at<float>(v, u) = hit.t;
            out.depth.at<float>(v, u) = hit.t * inv_norms[k];
            out.semantic.at<uint16_t>(v, u) = o.semantic_class;
            out.instance.at<uint16_t>(v, u) = o.instance_id;
            out.moving_id.at<uint16_t>(v, u) = o.moving ? o.instance_id : 0;
            out.material.at<uint16_t>(v, u) = im.materialOf(hit);
            out.sun_visible.at<uint8_t>(v, u) = lit ? 255 : 0;
            if (options.compute_normals) out.normal.at<cv::Vec3f>(v, u) = cv::Vec3f(n.x(), n.y(), n.z());
          }
          color *= lighting.exposure;
          out.linear_rgb.at<cv::Vec3f>(v, u) = cv::Vec3f(color.x(), color.y(), color.z());
        }
      }
    }
  });
  if (options.make_bgr) out.bgr = toSensorImage(out.linear_rgb, options.noise, noise_seed);
  return out;
}

cv::Mat toSensorImage(const cv::Mat& linear_rgb, const SensorNoise& noise, uint64_t seed) {
  CV_Assert(linear_rgb.type() == CV_32FC3);
  cv::Mat out(linear_rgb.size(), CV_8UC3);
  // Tone curve 255 * x^(1/gamma) as a table with linear interpolation.
  constexpr int kLut = 4096;
  std::vector<float> lut(kLut + 2);
  const double inv_gamma = 1.0 / std::max(static_cast<double>(noise.gamma), 0.1);
  for (int i = 0; i <= kLut + 1; ++i) lut[static_cast<size_t>(i)] = static_cast<float>(255.0 * std::pow(std::min(1.0, static_cast<double>(i) / kLut), inv_gamma));
  const bool noisy = noise.gaussian_sigma > 0 || noise.shot_noise > 0;
  const float g2 = noise.gaussian_sigma * noise.gaussian_sigma, s2 = noise.shot_noise * noise.shot_noise;
  tbb::parallel_for(tbb::blocked_range<int>(0, linear_rgb.rows, 8), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v < rows.end(); ++v) {
      const auto* in = linear_rgb.ptr<cv::Vec3f>(v);
      auto* o = out.ptr<cv::Vec3b>(v);
      for (int u = 0; u < linear_rgb.cols; ++u) {
        const uint64_t h = hash3(seed, static_cast<uint64_t>(v), static_cast<uint64_t>(u));
        for (int c = 0; c < 3; ++c) {
          const float x = std::clamp(in[u][c], 0.0f, 1.0f) * kLut;
          const int i = static_cast<int>(x);
          const float f = x - static_cast<float>(i);
          float val = lut[static_cast<size_t>(i)] + f * (lut[static_cast<size_t>(i) + 1] - lut[static_cast<size_t>(i)]);
          if (noisy) val += std::sqrt(g2 + s2 * val) * hashToNormalFast(splitmix64(h + static_cast<uint64_t>(c)));
          o[u][2 - c] = static_cast<uint8_t>(std::clamp(static_cast<int>(std::lround(val)), 0, 255));  // RGB -> BGR
        }
      }
    }
  });
  return out;
}

}  // namespace riw::synth
