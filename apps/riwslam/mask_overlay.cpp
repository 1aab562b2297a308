#include "mask_overlay.hpp"

#include <riw/core/error.hpp>

#include <opencv2/imgproc.hpp>

#include <map>

namespace riw::app {

cv::Vec3b instanceColour(uint16_t id) {
  // Hue steps of ~137.5 deg (golden angle) keep consecutive ids far apart; OpenCV hue is 0..179.
  const int hue = static_cast<int>((static_cast<long>(id) * 6875 / 100) % 180);
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(hue, 220, 255)), bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  return bgr.at<cv::Vec3b>(0, 0);
}

cv::Mat renderInstanceOverlay(const cv::Mat& bgr, const cv::Mat& ids, double alpha) {
  cv::Mat out;
  if (bgr.channels() == 1)
    cv::cvtColor(bgr, out, cv::COLOR_GRAY2BGR);
  else
    out = bgr.clone();
  if (ids.empty()) return out;
  if (ids.type() != CV_16UC1 || ids.size() != out.size())
    throw Error("renderInstanceOverlay: the id image must be CV_16UC1 of the image's size");
  std::map<uint16_t, cv::Vec3b> colours;
  for (int y = 0; y < out.rows; ++y) {
    const uint16_t* row = ids.ptr<uint16_t>(y);
    cv::Vec3b* px = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < out.cols; ++x) {
      const uint16_t id = row[x];
      if (!id) continue;
      auto it = colours.find(id);
      if (it == colours.end()) it = colours.emplace(id, instanceColour(id)).first;
      // Inner boundary: an 8-neighbour with another id (or the image border).
      bool boundary = false;
      for (int dy = -1; dy <= 1 && !boundary; ++dy)
        for (int dx = -1; dx <= 1 && !boundary; ++dx) {
          const int yy = y + dy, xx = x + dx;
          boundary = yy < 0 || xx < 0 || yy >= ids.rows || xx >= ids.cols || ids.at<uint16_t>(yy, xx) != id;
        }
      for (int k = 0; k < 3; ++k)
        px[x][k] = boundary ? it->second[k]
                            : cv::saturate_cast<uint8_t>((1.0 - alpha) * px[x][k] + alpha * it->second[k]);
    }
  }
  return out;
}

cv::Mat renderLabelledPointOverlay(const cv::Mat& bgr, const cv::Mat& ids, const std::vector<ProjectedLabel>& points) {
  cv::Mat out = renderInstanceOverlay(bgr, ids);
  for (const ProjectedLabel& p : points) {
    if (p.pixel.x < 0 || p.pixel.y < 0 || p.pixel.x >= ids.cols || p.pixel.y >= ids.rows) continue;
    const bool in_mask = ids.at<uint16_t>(p.pixel) != 0;
    if (!p.moving && !in_mask) continue;
    out.at<cv::Vec3b>(p.pixel) = p.moving ? cv::Vec3b(0, 255, 0) : cv::Vec3b(0, 0, 255);
  }
  return out;
}

}  // namespace riw::app
