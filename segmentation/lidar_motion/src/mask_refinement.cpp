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
  std::vector<ProjectedReturn> out;
  out.reserve(scan.size() / 3);
  for (size_t i = 0; i < scan.size(); ++i) {
    if (!scan.xyz[i].allFinite()) continue;
    const Eigen::Vector3d p = scan.xyz[i].cast<double>();
    const double depth = (calib.T_cam_velo(config.camera) * p).z();
    if (!(depth > config.min_depth)) continue;
    const auto uv = calib.projectVelodyne(config.camera, p);
    if (!uv) continue;
    const cv::Point px(static_cast<int>(std::lround(uv->x())), static_cast<int>(std::lround(uv->y())));
    if (px.x < 0 || px.y < 0 || px.x >= size.width || px.y >= size.height) continue;
    out.push_back({static_cast<uint32_t>(i), px, static_cast<float>(depth)});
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

}  // namespace

InstanceMasks refineMasksWithScan(const InstanceMasks& masks, const PointCloud& scan, const KittiCalibration& calib,
                                  const MaskRefinementConfig& config, MaskRefinementCounts* counts) {
  MaskRefinementCounts local;
  MaskRefinementCounts& n = counts ? *counts : local;
  n = {};
  InstanceMasks out;
  out.moving_points = masks.moving_points;
  if (masks.ids.empty()) return out;
  if (masks.ids.type() != CV_16UC1) throw Error("refineMasksWithScan: the instance ids must be a CV_16UC1 image");
  const cv::Size size = masks.ids.size();
  out.ids = cv::Mat::zeros(size, CV_16UC1);
  if (masks.scores.empty()) return out;

  // Non-ground returns within range, clustered from the seeds that lie in a mask.
  const std::vector<ProjectedReturn> returns = projectScan(scan, calib, size, config);
  const std::vector<uint8_t> ground = slam::classifyGround(scan, config.ground);
  const double max_range2 = config.max_range * config.max_range;
  std::vector<uint32_t> candidates, seeds;
  for (size_t i = 0; i < scan.size(); ++i)
    if (!ground[i] && scan.xyz[i].allFinite() && scan.xyz[i].squaredNorm() <= max_range2) candidates.push_back(i);
  for (const ProjectedReturn& p : returns)
    if (masks.ids.at<uint16_t>(p.pixel) != 0 && !ground[p.point]) seeds.push_back(p.point);
  const slam::VoxelClusterer clusterer(scan.xyz, candidates, config.cluster_tolerance);
  const std::vector<std::vector<uint32_t>> clusters = clusterer.clustersOf(seeds);
  std::vector<int> cluster_of_point(scan.size(), kOther);
  for (size_t c = 0; c < clusters.size(); ++c)
    for (uint32_t i : clusters[c]) cluster_of_point[i] = static_cast<int>(c);
  std::vector<ClusterShape> shapes = clusterShapes(clusters, scan, config);
  // A car's lowest 0.25 m (wheels) is ground to the classification and stays out of its mask:
  // letting the ground under an object's footprint join it (0.5 m cells) took more road beside
  // the cars than wheels on kitti-mini (point precision 01 36.4 -> 35.3 %, 08 67.9 -> 60.8 %).
  std::vector<int> owner_of(returns.size());
  for (size_t r = 0; r < returns.size(); ++r)
    owner_of[r] = ground[returns[r].point] ? kGround : cluster_of_point[returns[r].point];
  for (int o : owner_of)
    if (o >= 0) ++shapes[o].in_image;
  const cv::Mat owner = ownerImage(returns, owner_of, size, config);

  // What each mask holds: returns per owner, and the box of its returns per cluster.
  struct Holding {
    size_t total = 0;
    std::map<int, size_t> per_owner;
    std::map<int, std::vector<cv::Point>> cluster_pixels;
  };
  std::map<uint16_t, Holding> held;
  for (size_t r = 0; r < returns.size(); ++r) {
    const uint16_t id = masks.ids.at<uint16_t>(returns[r].pixel);
    if (id == 0) continue;
    Holding& h = held[id];
    ++h.total;
    ++h.per_owner[owner_of[r]];
    if (owner_of[r] >= 0) h.cluster_pixels[owner_of[r]].push_back(returns[r].pixel);
  }

  // Lower scores first, so a higher score keeps a pixel two instances claim.
  std::vector<std::pair<float, uint16_t>> order;
  for (const auto& [id, score] : masks.scores) order.emplace_back(score, id);
  std::sort(order.begin(), order.end());
  for (const auto& [score, id] : order) {
    ++n.instances;
    const Holding& h = held[id];
    // The object is the cluster with most returns in the mask, weighted by the share of its
    // returns that the mask holds: a guardrail or a wall that a car's mask spills onto holds
    // more returns than a far car's roof, but the mask holds a small part of it.
    size_t on_clusters = 0;
    int best = kOther;
    double best_weight = 0;
    for (const auto& [o, k] : h.per_owner)
      if (o >= 0 && !shapes[o].surface) {
        on_clusters += k;
        const double weight = static_cast<double>(k) * k / static_cast<double>(std::max<size_t>(1, shapes[o].in_image));
        if (weight > best_weight) best = o, best_weight = weight;
      }
    const cv::Mat in_mask = masks.ids == id;
    cv::Mat keep;
    if (on_clusters >= config.min_support_points) {
      // One mask, one object: the object's support within the mask, and the gaps without a
      // return inside the box of its returns there; the whole support when the mask holds most of it.
      ++n.cut;
      const cv::Rect box = padded(cv::boundingRect(h.cluster_pixels.at(best)), config) & cv::Rect({}, size);
      cv::Mat gaps = cv::Mat::zeros(size, CV_8UC1);
      gaps(box).setTo(255, owner(box) == kNoReturn);
      keep = in_mask & ((owner == best) | gaps);
      const ClusterShape& shape = shapes[best];
      if (shape.object_sized && h.per_owner.at(best) >= config.grow_share * shape.in_image) {
        ++n.grown;
        keep |= owner == best;
      }
    } else if (h.total >= config.min_points_to_judge && on_clusters < config.min_object_share * h.total) {
      ++n.dropped;
      continue;
    } else {
      ++n.unsupported;
      keep = in_mask;
    }
    if (cv::countNonZero(keep) == 0) continue;
    out.ids.setTo(id, keep);
    out.scores[id] = score;
  }
  // A lower-scored instance that a higher one covered entirely is gone.
  for (auto it = out.scores.begin(); it != out.scores.end();)
    it = cv::countNonZero(out.ids == it->first) == 0 ? out.scores.erase(it) : std::next(it);
  return out;
}

}  // namespace riw::lidar_motion
