#include <riw/segmentation/kitti_point_metrics.hpp>

#include <riw/core/error.hpp>

#include <algorithm>
#include <cmath>
#include <map>

namespace riw {

namespace {

/// SemanticKITTI classes without ground truth: 0 unlabeled, 1 outlier.
bool carriesTruth(uint16_t cls) { return cls > 1; }

/// a / b, with the convention of InstanceMetrics for b == 0: `if_undefined`.
double ratio(size_t a, size_t b, double if_undefined) {
  return b == 0 ? if_undefined : static_cast<double>(a) / static_cast<double>(b);
}

}  // namespace

std::vector<ProjectedLabel> projectLabels(const PointCloud& scan, const KittiCalibration& calib, cv::Size size,
                                          int camera) {
  std::vector<ProjectedLabel> out;
  if (!scan.hasLabels()) return out;
  for (size_t i = 0; i < scan.size(); ++i) {
    const uint32_t label = scan.label[i];
    if (!carriesTruth(labelClass(label))) continue;
    const auto uv = calib.projectVelodyne(camera, scan.xyz[i].cast<double>());  // nullopt behind the camera
    if (!uv) continue;
    const cv::Point pixel(static_cast<int>(std::lround(uv->x())), static_cast<int>(std::lround(uv->y())));
    if (pixel.x < 0 || pixel.y < 0 || pixel.x >= size.width || pixel.y >= size.height) continue;
    const bool moving = isMovingClass(labelClass(label));
    out.push_back({pixel, moving, moving ? label : 0u});
  }
  return out;
}

PointMetricCounts& PointMetricCounts::operator+=(const PointMetricCounts& o) {
  frames += o.frames;
  labelled_in_masks += o.labelled_in_masks;
  moving_in_masks += o.moving_in_masks;
  moving_points += o.moving_points;
  instances += o.instances;
  instances_found += o.instances_found;
  false_instances += o.false_instances;
  return *this;
}

double PointMetricCounts::pointPrecision() const {
  return ratio(moving_in_masks, labelled_in_masks, moving_points == 0 ? 1.0 : 0.0);
}
double PointMetricCounts::pointRecall() const {
  return ratio(moving_in_masks, moving_points, labelled_in_masks == 0 ? 1.0 : 0.0);
}
double PointMetricCounts::instanceRecall() const {
  return ratio(instances_found, instances, labelled_in_masks == 0 ? 1.0 : 0.0);
}
double PointMetricCounts::falseInstancesPerFrame() const { return ratio(false_instances, frames, 0.0); }

PointMetricCounts countPointMetrics(const cv::Mat& predicted, const std::vector<ProjectedLabel>& points,
                                    const PointMetricConfig& config) {
  if (predicted.empty() || predicted.type() != CV_16UC1)
    throw Error("countPointMetrics: the predicted id image must be a non-empty CV_16UC1 image");
  struct MaskPoints {
    size_t moving = 0, fixed = 0;
  };
  std::map<uint16_t, MaskPoints> masks;                        // predicted id -> its labelled points
  std::map<uint32_t, std::map<uint16_t, size_t>> instances;    // moving label -> predicted id -> points
  PointMetricCounts c;
  c.frames = 1;
  for (const ProjectedLabel& p : points) {
    if (p.pixel.x < 0 || p.pixel.y < 0 || p.pixel.x >= predicted.cols || p.pixel.y >= predicted.rows) continue;
    const uint16_t id = predicted.at<uint16_t>(p.pixel);
    if (p.moving) {
      ++c.moving_points;
      ++instances[p.instance][id];  // id 0 counts the instance's points outside every mask
    }
    if (id == 0) continue;
    ++c.labelled_in_masks;
    if (p.moving) {
      ++c.moving_in_masks;
      ++masks[id].moving;
    } else {
      ++masks[id].fixed;
    }
  }
  for (const auto& [id, m] : masks)
    if (m.moving == 0 && m.fixed >= config.min_false_points) ++c.false_instances;
  for (const auto& [label, by_mask] : instances) {
    size_t total = 0, best = 0;
    for (const auto& [id, n] : by_mask) {
      total += n;
      if (id != 0) best = std::max(best, n);
    }
    if (total < config.min_instance_points) continue;
    ++c.instances;
    if (static_cast<double>(best) >= config.found_fraction * static_cast<double>(total)) ++c.instances_found;
  }
  return c;
}

}  // namespace riw
