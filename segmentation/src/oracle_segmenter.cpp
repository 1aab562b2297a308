#include <riw/segmentation/oracle_segmenter.hpp>

#include <riw/core/error.hpp>

#include <opencv2/imgproc.hpp>

#include <string>

namespace riw {

OracleSegmenter::OracleSegmenter(const SegmenterOptions& options) {
  // Other keys are ignored: compare passes its unprefixed options to every segmenter.
  if (const auto it = options.find("splat_radius"); it != options.end()) {
    const std::string& value = it->second;
    size_t used = 0;
    int radius = -1;
    try {
      radius = std::stoi(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != value.size() || radius < 0 || radius > 64)
      throw Error("oracle: splat_radius must be an integer in [0, 64], got '" + value + "'");
    splat_radius_ = radius;
  }
}

InstanceMasks masksFromLabels(const PointCloud& scan, const KittiCalibration& calib, cv::Size size, int radius) {
  InstanceMasks m;
  m.ids = cv::Mat::zeros(size, CV_16UC1);
  if (!scan.hasLabels()) return m;
  // Nearest point wins per pixel so that overlapping instances stay separated by depth.
  cv::Mat depth(size, CV_32FC1, cv::Scalar(1e9f));
  const SE3 T = calib.T_cam0_velo;
  for (size_t i = 0; i < scan.size(); ++i) {
    const uint32_t label = scan.label[i];
    if (!isMovingClass(labelClass(label))) continue;
    const Eigen::Vector3d pv = scan.xyz[i].cast<double>();
    const auto uv = calib.projectVelodyne(2, pv);
    if (!uv) continue;
    const float z = static_cast<float>((T * pv).z());
    uint16_t id = labelInstance(label);
    if (id == 0) id = 0xFFFF;  // moving point without an instance id
    const int u = static_cast<int>(std::lround(uv->x())), v = static_cast<int>(std::lround(uv->y()));
    for (int dv = -radius; dv <= radius; ++dv)
      for (int du = -radius; du <= radius; ++du) {
        const int x = u + du, y = v + dv;
        if (x < 0 || y < 0 || x >= size.width || y >= size.height || du * du + dv * dv > radius * radius) continue;
        if (z < depth.at<float>(y, x)) {
          depth.at<float>(y, x) = z;
          m.ids.at<uint16_t>(y, x) = id;
        }
      }
    m.scores[id] = 1.0f;
  }
  return m;
}

InstanceMasks OracleSegmenter::segment(const cv::Mat& image_t, const cv::Mat&, const SegmentationContext& ctx) {
  InstanceMasks m;
  if (!ctx.gt_moving_mask.empty()) {
    m.ids = ctx.gt_moving_mask.clone();
    for (int y = 0; y < m.ids.rows; ++y) {
      const uint16_t* row = m.ids.ptr<uint16_t>(y);
      for (int x = 0; x < m.ids.cols; ++x)
        if (row[x]) m.scores[row[x]] = 1.0f;
    }
    return m;
  }
  if (ctx.scan && ctx.calib) return masksFromLabels(*ctx.scan, *ctx.calib, image_t.size(), splat_radius_);
  m.ids = cv::Mat::zeros(image_t.rows, image_t.cols, CV_16UC1);
  return m;
}

}  // namespace riw
