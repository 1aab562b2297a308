#pragma once
// "WxH" of an image, for error messages.
#include <opencv2/core.hpp>

#include <string>

namespace riw {

inline std::string sizeText(const cv::Mat& m) { return std::to_string(m.cols) + "x" + std::to_string(m.rows); }

}  // namespace riw
