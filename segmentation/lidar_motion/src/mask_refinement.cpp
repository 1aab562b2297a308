#include <riw/core/error.hpp>
#include <riw/lidar_motion/mask_refinement.hpp>
#include <riw/slam/dynamic/clustering.hpp>
#include <riw/slam/lidar/registration.hpp>  // fitPlane

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace riw::lidar_motion {

namespace {

// Owners of a pixel besides a cluster index (>= 0).
constexpr int kNoReturn = -1, kGround = -2, kOther = -3;

struct ProjectedReturn {
  uint32_t point;
  cv::Point pixel;  // rounded, as the KITTI point metrics project labels
  float depth;      // m, along the camera's axis
};

std::vector<ProjectedReturn> projectScan(const PointCloud& scan, const KittiCalibration& calib, cv::Size size,
                                         const MaskRefinementConfig& config) {
  // P_cam * T_cam0_velo, as KittiCalibration::projectVelodyne, once; its third row is the depth.
  const Eigen::Matrix4d T = calib.T_cam0_velo.matrix();
  const Eigen::Matrix<float, 3, 4> P = (calib.P[config.camera] * T).cast<float>();
  std::vector<ProjectedReturn> out;
  out.reserve(scan.size() / 3);
  for (size_t i = 0; i < scan.size(); ++i) {
    if (!scan.xyz[i].allFinite()) continue;
    const Eigen::Vector3f h = P.leftCols<3>() * scan.xyz[i] + P.col(3);
    if (!(h.z() > config.min_depth)) continue;
    const cv::Point px(static_cast<int>(std::lround(h.x() / h.z())), static_cast<int>(std::lround(h.y() / h.z())));
    if (px.x < 0 || px.y < 0 || px.x >= size.width || px.y >= size.height) continue;
    out.push_back({static_cast<uint32_t>(i), px, h.z()});
  }
  return out;
}

/// Which return each pixel shows: the nearest one whose footprint covers it (kNoReturn: none).
cv::Mat ownerImage(const std::vector<ProjectedReturn>& returns, const std::vector<int>& owner_of, cv::Size size,
                   const MaskRefinementConfig& config) {
  cv::Mat owner(size, CV_32SC1, cv::Scalar(kNoReturn));
  cv::Mat depth(size, CV_32FC1, cv::Scalar(std::numeric_limits<float>::infinity()));
  for (size_t r = 0; r < returns.size(); ++r) {
    const ProjectedReturn& p = returns[r];
    const int x0 = std::max(0, p.pixel.x - config.splat_half_width), x1 = std::min(size.width - 1, p.pixel.x + config.splat_half_width);
    const int y0 = std::max(0, p.pixel.y - config.splat_half_height), y1 = std::min(size.height - 1, p.pixel.y + config.splat_half_height);
    for (int y = y0; y <= y1; ++y) {
      float* d = depth.ptr<float>(y);
      int* o = owner.ptr<int>(y);
      for (int x = x0; x <= x1; ++x)
        if (p.depth < d[x]) d[x] = p.depth, o[x] = owner_of[r];
    }
  }
  return owner;
}

struct ClusterShape {
  bool object_sized = false;
  bool surface = false;    // road the ground classification missed: flat and level, or too low
  size_t in_image = 0;     // projected returns it owns
  cv::Rect box;            // their pixels' box
};

std::vector<ClusterShape> clusterShapes(const std::vector<std::vector<uint32_t>>& clusters, const PointCloud& scan,
                                        const MaskRefinementConfig& config) {
  std::vector<ClusterShape> shapes(clusters.size());
  for (size_t c = 0; c < clusters.size(); ++c) {
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
    for (uint32_t i : clusters[c]) lo = lo.cwiseMin(scan.xyz[i]), hi = hi.cwiseMax(scan.xyz[i]);
    const Eigen::Vector3f extent = hi - lo;
    shapes[c].object_sized = extent.head<2>().norm() <= config.max_extent && extent.z() <= config.max_height;
    std::vector<Eigen::Vector3d> points;
    points.reserve(clusters[c].size());
    for (uint32_t i : clusters[c]) points.push_back(scan.xyz[i].cast<double>());
    const slam::lidar::PlaneFit plane = slam::lidar::fitPlane(points, config.surface_max_deviation);
    shapes[c].surface = extent.z() < config.min_object_height ||
                        (plane.ok && std::abs(plane.normal.z()) >= std::cos(config.surface_max_tilt));
  }
  return shapes;
}

cv::Rect padded(const cv::Rect& box, const MaskRefinementConfig& config) {
  return cv::Rect(box.x - config.splat_half_width, box.y - config.splat_half_height,
                  box.width + 2 * config.splat_half_width, box.height + 2 * config.splat_half_height);
}

/// The scan as the camera sees it: its returns, the non-ground clusters that reach a mask, and
/// who owns each return and each pixel.
struct ScanObjects {
  std::vector<ProjectedReturn> returns;
  std::vector<int> owner_of;  // per return: a cluster index, kGround or kOther
  std::vector<std::vector<uint32_t>> clusters;  // point indices
  std::vector<ClusterShape> shapes;
  cv::Mat owner;              // CV_32SC1 (ownerImage)
};

ScanObjects scanObjects(const cv::Mat& ids, const PointCloud& scan, const KittiCalibration& calib,
                        const MaskRefinementConfig& config) {
  ScanObjects s;
  s.returns = projectScan(scan, calib, ids.size(), config);
  const std::vector<uint8_t> ground = slam::classifyGround(scan, config.ground);
  const double max_range2 = config.max_range * config.max_range;
  std::vector<uint32_t> candidates, seeds;
  for (size_t i = 0; i < scan.size(); ++i)
    if (!ground[i] && scan.xyz[i].allFinite() && scan.xyz[i].squaredNorm() <= max_range2) candidates.push_back(i);
  for (const ProjectedReturn& p : s.returns)
    if (ids.at<uint16_t>(p.pixel) != 0 && !ground[p.point]) seeds.push_back(p.point);
  s.clusters = slam::VoxelClusterer(scan.xyz, candidates, config.cluster_tolerance).clustersOf(seeds);
  std::vector<int> cluster_of_point(scan.size(), kOther);
  for (size_t c = 0; c < s.clusters.size(); ++c)
    for (uint32_t i : s.clusters[c]) cluster_of_point[i] = static_cast<int>(c);
  s.shapes = clusterShapes(s.clusters, scan, config);
  // A car's lowest 0.25 m (wheels) is ground to the classification and stays out of its mask:
  // letting the ground under an object's footprint join it (0.5 m cells) took more road beside
  // the cars than wheels on kitti-mini (point precision 01 36.4 -> 35.3 %, 08 67.9 -> 60.8 %).
  s.owner_of.resize(s.returns.size());
  for (size_t r = 0; r < s.returns.size(); ++r) {
    s.owner_of[r] = ground[s.returns[r].point] ? kGround : cluster_of_point[s.returns[r].point];
    if (s.owner_of[r] < 0) continue;
    ClusterShape& shape = s.shapes[s.owner_of[r]];
    ++shape.in_image;
    shape.box |= cv::Rect(s.returns[r].pixel, cv::Size(1, 1));
  }
  s.owner = ownerImage(s.returns, s.owner_of, ids.size(), config);
  return s;
}

/// What a mask holds: its returns per owner, and the box of its returns per cluster.
struct Holding {
  size_t total = 0;
  std::map<int, size_t> per_owner;
  std::map<int, cv::Rect> cluster_boxes;
};

std::map<uint16_t, Holding> holdings(const cv::Mat& ids, const ScanObjects& s) {
  std::map<uint16_t, Holding> held;
  for (size_t r = 0; r < s.returns.size(); ++r) {
    const uint16_t id = ids.at<uint16_t>(s.returns[r].pixel);
    if (id == 0) continue;
    Holding& h = held[id];
    ++h.total;
    ++h.per_owner[s.owner_of[r]];
    if (s.owner_of[r] >= 0) h.cluster_boxes[s.owner_of[r]] |= cv::Rect(s.returns[r].pixel, cv::Size(1, 1));
  }
  return held;
}

/// The object of a mask: the cluster with most returns in it, weighted by the share of the
/// cluster's returns that the mask holds (a guardrail or a wall that a car's mask spills onto
/// holds more returns than a far car's roof, but the mask holds a small part of it); kOther when
/// none. `on_objects`: the mask's returns on clusters that are not surfaces.
int objectOf(const Holding& h, const std::vector<ClusterShape>& shapes, size_t& on_objects) {
  on_objects = 0;
  int best = kOther;
  double best_weight = 0;
  for (const auto& [o, k] : h.per_owner) {
    if (o < 0 || shapes[o].surface) continue;
    on_objects += k;
    const double weight = static_cast<double>(k) * k / static_cast<double>(std::max<size_t>(1, shapes[o].in_image));
    if (weight > best_weight) best = o, best_weight = weight;
  }
  return best;
}

/// The box of each id's pixels, in one pass.
std::map<uint16_t, cv::Rect> idBoxes(const cv::Mat& ids) {
  std::map<uint16_t, cv::Rect> boxes;
  for (int y = 0; y < ids.rows; ++y) {
    const uint16_t* row = ids.ptr<uint16_t>(y);
    for (int x = 0; x < ids.cols; ++x)
      if (row[x]) boxes[row[x]] |= cv::Rect(x, y, 1, 1);
  }
  return boxes;
}

/// One mask, one object: the object's support within the mask, and the pixels without a return
/// inside the box of its returns there; the whole support when the mask holds most of it.
/// Returns the kept pixels of `roi` (the mask's box, grown to the object's when it grows).
cv::Mat cutToObject(const cv::Mat& ids, uint16_t id, cv::Rect& roi, const Holding& h, int object,
                    const ScanObjects& s, const MaskRefinementConfig& config, bool& grown) {
  const ClusterShape& shape = s.shapes[object];
  grown = shape.object_sized && h.per_owner.at(object) >= config.grow_share * shape.in_image;
  const cv::Rect image({}, ids.size());
  if (grown) roi = (roi | padded(shape.box, config)) & image;
  const cv::Rect box = padded(h.cluster_boxes.at(object), config) & roi;
  const cv::Mat owner = s.owner(roi);
  cv::Mat gaps = cv::Mat::zeros(roi.size(), CV_8UC1);
  const cv::Rect local = box - roi.tl();
  gaps(local).setTo(255, owner(local) == kNoReturn);
  cv::Mat keep = (ids(roi) == id) & ((owner == object) | gaps);
  if (grown) keep |= owner == object;
  return keep;
}

}  // namespace

InstanceMasks refineMasksWithScan(const InstanceMasks& masks, const PointCloud& scan, const KittiCalibration& calib,
                                  const MaskRefinementConfig& config, MaskRefinementCounts* counts, MaskObjects* objects) {
  MaskRefinementCounts local;
  MaskRefinementCounts& n = counts ? *counts : local;
  n = {};
  if (objects) objects->clear();
  std::map<uint16_t, int> object_of;  // cut instances' clusters
  InstanceMasks out;
  out.moving_points = masks.moving_points;
  if (masks.ids.empty()) return out;
  if (masks.ids.type() != CV_16UC1) throw Error("refineMasksWithScan: the instance ids must be a CV_16UC1 image");
  if (config.camera < 0 || config.camera > 3) throw Error("refineMasksWithScan: camera must be 0-3 (KITTI P0-P3)");
  out.ids = cv::Mat::zeros(masks.ids.size(), CV_16UC1);
  if (masks.scores.empty()) return out;
  const ScanObjects objects_of_scan = scanObjects(masks.ids, scan, calib, config);
  const std::map<uint16_t, Holding> held = holdings(masks.ids, objects_of_scan);
  const Holding no_returns;  // a mask that no return falls in
  const std::map<uint16_t, cv::Rect> boxes = idBoxes(masks.ids);

  // Lower scores first, so a higher score keeps a pixel two instances claim.
  std::vector<std::pair<float, uint16_t>> order;
  for (const auto& [id, score] : masks.scores) order.emplace_back(score, id);
  std::sort(order.begin(), order.end());
  for (const auto& [score, id] : order) {
    ++n.instances;
    const auto box = boxes.find(id);
    if (box == boxes.end()) continue;  // a score without pixels
    cv::Rect roi = box->second;
    const auto holding = held.find(id);
    const Holding& h = holding != held.end() ? holding->second : no_returns;
    size_t on_objects = 0;
    const int object = objectOf(h, objects_of_scan.shapes, on_objects);
    cv::Mat keep;
    if (on_objects >= config.min_support_points) {
      bool grown = false;
      keep = cutToObject(masks.ids, id, roi, h, object, objects_of_scan, config, grown);
      ++n.cut;
      n.grown += grown ? 1 : 0;
      object_of[id] = object;
    } else if (h.total >= config.min_points_to_judge && on_objects < config.min_object_share * h.total) {
      ++n.dropped;
      continue;
    } else {
      ++n.unsupported;
      keep = masks.ids(roi) == id;
    }
    out.ids(roi).setTo(id, keep);
    out.scores[id] = score;
  }
  // An instance left without pixels (cut to nothing, or covered by higher scores) is gone.
  const std::map<uint16_t, cv::Rect> kept = idBoxes(out.ids);
  for (auto it = out.scores.begin(); it != out.scores.end();) it = kept.count(it->first) ? std::next(it) : out.scores.erase(it);
  if (objects)
    for (const auto& [id, object] : object_of)
      if (out.scores.count(id)) (*objects)[id] = objects_of_scan.clusters[object];
  return out;
}

}  // namespace riw::lidar_motion
