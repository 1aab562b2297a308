#include <riw/core/error.hpp>
#include <riw/slam/visual/image_pyramid.hpp>

#include <opencv2/imgproc.hpp>

namespace riw::visual {

cv::Mat toGrayFloat(const cv::Mat& image) {
  if (image.empty()) throw Error("visual: empty image");
  cv::Mat gray;
  switch (image.channels()) {
    case 1: gray = image; break;
    case 3: cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY); break;
    case 4: cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY); break;
    default: throw Error("visual: unsupported image with " + std::to_string(image.channels()) + " channels");
  }
  cv::Mat out;
  switch (gray.depth()) {
    case CV_8U: gray.convertTo(out, CV_32F); break;
    case CV_16U: gray.convertTo(out, CV_32F, 255.0 / 65535.0); break;
    case CV_32F: out = gray.clone(); break;
    default: throw Error("visual: unsupported image depth (expected 8-bit, 16-bit or float)");
  }
  return out;
}

PinholeCamera levelCamera(const PinholeCamera& camera, int level) {
  const double s = 1.0 / static_cast<double>(1 << level);
  PinholeCamera c;
  c.fx = camera.fx * s;
  c.fy = camera.fy * s;
  c.cx = (camera.cx + 0.5) * s - 0.5;
  c.cy = (camera.cy + 0.5) * s - 0.5;
  c.width = camera.width >> level;
  c.height = camera.height >> level;
  return c;
}

namespace {

// Interleaves I with its central-difference gradient; the one-pixel border gets zero
// gradient (lookups never use it: inside() keeps a border of at least one pixel).
void withGradients(const cv::Mat& gray, cv::Mat& out) {
  const int w = gray.cols, h = gray.rows;
  out.create(h, w, CV_32FC3);
  for (int v = 0; v < h; ++v) {
    const float* row = gray.ptr<float>(v);
    float* o = out.ptr<float>(v);
    if (v == 0 || v + 1 == h) {
      for (int u = 0; u < w; ++u) {
        o[3 * u] = row[u];
        o[3 * u + 1] = o[3 * u + 2] = 0.0f;
      }
      continue;
    }
    const float* up = gray.ptr<float>(v - 1);
    const float* down = gray.ptr<float>(v + 1);
    o[0] = row[0];
    o[1] = o[2] = 0.0f;
    o[3 * (w - 1)] = row[w - 1];
    o[3 * (w - 1) + 1] = o[3 * (w - 1) + 2] = 0.0f;
    for (int u = 1; u + 1 < w; ++u) {
      o[3 * u] = row[u];
      o[3 * u + 1] = 0.5f * (row[u + 1] - row[u - 1]);
      o[3 * u + 2] = 0.5f * (down[u] - up[u]);
    }
  }
}

void halve(const cv::Mat& gray, cv::Mat& out) {
  const int w = gray.cols / 2, h = gray.rows / 2;
  out.create(h, w, CV_32F);
  for (int v = 0; v < h; ++v) {
    const float* r0 = gray.ptr<float>(2 * v);
    const float* r1 = gray.ptr<float>(2 * v + 1);
    float* o = out.ptr<float>(v);
    for (int u = 0; u < w; ++u) o[u] = 0.25f * (r0[2 * u] + r0[2 * u + 1] + r1[2 * u] + r1[2 * u + 1]);
  }
}

}  // namespace

ImagePyramid::ImagePyramid(const cv::Mat& image, int levels) { assign(image, levels); }

void ImagePyramid::assign(const cv::Mat& image, int levels) {
  if (levels < 1) throw Error("visual: pyramid needs at least one level");
  if ((image.cols >> (levels - 1)) < 8 || (image.rows >> (levels - 1)) < 8)
    throw Error("visual: image too small for " + std::to_string(levels) + " pyramid levels");
  if (image.type() == CV_8UC3) {  // the common case, without fresh allocations
    cv::cvtColor(image, gray8_, cv::COLOR_BGR2GRAY);
    gray8_.convertTo(gray_[0], CV_32F);
  } else {
    gray_[0] = toGrayFloat(image);
  }
  levels_.resize(levels);
  for (int l = 0; l < levels; ++l) {
    const cv::Mat& gray = gray_[l % 2];
    withGradients(gray, levels_[l]);
    if (l + 1 < levels) halve(gray, gray_[(l + 1) % 2]);
  }
}

}  // namespace riw::visual
