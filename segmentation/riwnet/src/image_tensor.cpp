#include "image_tensor.hpp"

#include <opencv2/imgproc.hpp>

namespace riw::riwnet::detail {

torch::Tensor rgbTensor(const cv::Mat& image, int width, int height) {
  cv::Mat src = image;
  if (src.channels() == 1) cv::cvtColor(src, src, cv::COLOR_GRAY2BGR);
  if (width > 0 && height > 0 && (src.cols != width || src.rows != height)) cv::resize(src, src, {width, height});
  cv::Mat rgb;
  cv::cvtColor(src, rgb, cv::COLOR_BGR2RGB);
  rgb.convertTo(rgb, CV_32FC3, 1.0 / 255.0);
  const torch::Tensor t = torch::from_blob(rgb.data, {1, rgb.rows, rgb.cols, 3}, torch::kFloat32);
  return t.permute({0, 3, 1, 2}).clone(at::MemoryFormat::Contiguous);  // owns its memory
}

}  // namespace riw::riwnet::detail
