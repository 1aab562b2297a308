#include <riw/core/error.hpp>
#include <riw/riwnet/augment.hpp>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <set>

namespace riw::riwnet {

namespace {

int uniformInt(std::mt19937_64& rng, int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); }
double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo == hi ? lo : std::uniform_real_distribution<double>(lo, hi)(rng);
}

/// Resized by the draw's scale, then cropped or pasted (zeros around) into a canvas.
cv::Mat rescaleInto(const cv::Mat& src, const AugmentDraw& d, int width, int height, int canvas_w, int canvas_h,
                    int interpolation) {
  const int sw = std::max(1, static_cast<int>(std::lround(width * d.scale)));
  const int sh = std::max(1, static_cast<int>(std::lround(height * d.scale)));
  cv::Mat scaled;
  cv::resize(src, scaled, cv::Size(sw, sh), 0, 0, interpolation);
  cv::Mat canvas = cv::Mat::zeros(canvas_h, canvas_w, src.type());
  // Crop when larger than the input, paste when smaller (per axis).
  const int cx = sw >= width ? d.offset_x : 0, px = sw >= width ? 0 : d.offset_x;
  const int cy = sh >= height ? d.offset_y : 0, py = sh >= height ? 0 : d.offset_y;
  const int w = std::min(width, sw), h = std::min(height, sh);
  scaled(cv::Rect(cx, cy, w, h)).copyTo(canvas(cv::Rect(px, py, w, h)));
  if (d.flip) {
    cv::Mat roi = canvas(cv::Rect(0, 0, width, height));
    cv::flip(roi.clone(), roi, 1);
  }
  return canvas;
}

torch::Tensor toRgbTensor(const cv::Mat& bgr) {
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return torch::from_blob(rgb.data, {rgb.rows, rgb.cols, 3}, torch::kUInt8)
      .permute({2, 0, 1})
      .to(torch::kFloat32)
      .div_(255.0)
      .contiguous();
}

}  // namespace

AugmentDraw drawAugment(const AugmentConfig& c, int width, int height, std::mt19937_64& rng) {
  AugmentDraw d;
  d.scale = uniform(rng, c.scale_min, c.scale_max);
  const int sw = std::max(1, static_cast<int>(std::lround(width * d.scale)));
  const int sh = std::max(1, static_cast<int>(std::lround(height * d.scale)));
  d.offset_x = uniformInt(rng, 0, std::abs(sw - width));
  d.offset_y = uniformInt(rng, 0, std::abs(sh - height));
  d.flip = std::bernoulli_distribution(c.flip_probability)(rng);
  d.brightness = uniform(rng, 1 - c.brightness, 1 + c.brightness);
  d.contrast = uniform(rng, 1 - c.contrast, 1 + c.contrast);
  d.saturation = uniform(rng, 1 - c.saturation, 1 + c.saturation);
  d.hue = uniform(rng, -c.hue, c.hue);
  return d;
}

torch::Tensor colourJitter(const torch::Tensor& rgb, const AugmentDraw& d) {
  torch::Tensor x = rgb * d.brightness;
  const auto grey = [](const torch::Tensor& t) { return 0.299 * t[0] + 0.587 * t[1] + 0.114 * t[2]; };
  if (d.contrast != 1) {
    const torch::Tensor mean = grey(x.clamp(0, 1)).mean();
    x = (x.clamp(0, 1) - mean) * d.contrast + mean;
  }
  if (d.saturation != 1) {
    const torch::Tensor g = grey(x.clamp(0, 1)).unsqueeze(0);
    x = (x.clamp(0, 1) - g) * d.saturation + g;
  }
  if (d.hue != 0) {
    // A hue shift is a rotation of the chroma plane: rotate (I, Q) of YIQ by 2*pi*hue.
    const double a = 2 * M_PI * d.hue, c = std::cos(a), s = std::sin(a);
    const torch::Tensor to_yiq = torch::tensor({{0.299, 0.587, 0.114}, {0.596, -0.274, -0.322}, {0.211, -0.523, 0.312}},
                                               torch::kFloat64);
    const torch::Tensor rot = torch::tensor({{1.0, 0.0, 0.0}, {0.0, c, -s}, {0.0, s, c}}, torch::kFloat64);
    const torch::Tensor m = torch::linalg_inv(to_yiq).matmul(rot).matmul(to_yiq).to(torch::kFloat32);
    x = torch::einsum("ij,jhw->ihw", {m, x.clamp(0, 1)});
  }
  return x.clamp(0, 1).contiguous();
}

GroundTruth truthFromIds(const cv::Mat& ids) {
  if (ids.type() != CV_16UC1) throw Error("truthFromIds: ids must be CV_16UC1");
  std::set<uint16_t> present;
  for (int r = 0; r < ids.rows; ++r) {
    const uint16_t* row = ids.ptr<uint16_t>(r);
    for (int c = 0; c < ids.cols; ++c)
      if (row[c] != 0) present.insert(row[c]);
  }
  GroundTruth gt;
  gt.masks = torch::zeros({static_cast<int64_t>(present.size()), ids.rows, ids.cols}, torch::kUInt8);
  gt.labels = torch::zeros({static_cast<int64_t>(present.size())}, torch::kInt64);
  int64_t k = 0;
  for (uint16_t id : present) {
    cv::Mat m = ids == id;  // 255 inside
    gt.masks[k++].copy_(torch::from_blob(m.data, {ids.rows, ids.cols}, torch::kUInt8).div(255));
  }
  return gt;
}

TrainingExample applyAugment(const cv::Mat& image_t, const cv::Mat& image_t1, const cv::Mat& mask_t,
                             const AugmentDraw& d, int width, int height, int padded_width, int padded_height) {
  if (image_t.empty() || image_t.type() != CV_8UC3 || image_t1.type() != CV_8UC3)
    throw Error("augment: images must be 8-bit BGR");
  if (image_t1.size() != image_t.size() || mask_t.size() != image_t.size())
    throw Error("augment: images and mask differ in size");
  if (mask_t.type() != CV_16UC1) throw Error("augment: the mask must be CV_16UC1");
  // Area averaging when shrinking (KITTI frames are about twice the input size): no aliasing.
  const bool shrinking = image_t.cols > width * d.scale;
  const int interp = shrinking ? cv::INTER_AREA : cv::INTER_LINEAR;
  TrainingExample ex;
  ex.rgb_t = colourJitter(toRgbTensor(rescaleInto(image_t, d, width, height, width, height, interp)), d);
  ex.rgb_t1 = colourJitter(toRgbTensor(rescaleInto(image_t1, d, width, height, width, height, interp)), d);
  ex.truth = truthFromIds(rescaleInto(mask_t, d, width, height, padded_width, padded_height, cv::INTER_NEAREST));
  return ex;
}

}  // namespace riw::riwnet
