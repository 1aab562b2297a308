#pragma once
// OpenCV images (BGR or grey, 8-bit) -> LibTorch RGB tensors [1, 3, H, W] in [0, 1].
#include <opencv2/core.hpp>
#include <torch/torch.h>

namespace riw::riwnet::detail {

/// Optionally resized to width x height first (0 = keep the size).
torch::Tensor rgbTensor(const cv::Mat& image, int width = 0, int height = 0);

}  // namespace riw::riwnet::detail
