#pragma once
// Private: input checks shared by the weather effects (bad buffers -> one-line riw::Error).
#include <riw/core/error.hpp>

#include <opencv2/core.hpp>
#include <string>

namespace riw::weather::detail {

inline void requireImage(const cv::Mat& rgb, const char* what) {
  if (rgb.empty() || rgb.type() != CV_32FC3)
    throw Error(std::string(what) + ": linear_rgb must be a non-empty CV_32FC3 image");
}

inline void requireBuffer(const cv::Mat& buf, const cv::Mat& rgb, int type, const char* what, const char* name,
                          bool optional) {
  if (buf.empty()) {
    if (optional) return;
    throw Error(std::string(what) + ": the " + name + " buffer is missing");
  }
  if (buf.type() != type || buf.size() != rgb.size())
    throw Error(std::string(what) + ": the " + name + " buffer must match the image size and type");
}

}  // namespace riw::weather::detail
