#include <riw/core/config.hpp>
#include <riw/core/error.hpp>
#include <riw/core/timing.hpp>
#include <riw/slam/dynamic/clustering.hpp>
#include <riw/slam/dynamic/dynamic_filter.hpp>

#include <algorithm>
#include <limits>

namespace riw::slam {

void DynamicFilterConfig::read(ConfigReader& section) {
  section.get("camera", camera, 0, 3)
      .get("visual_dilation_px", visual_dilation_px, 0, 100)
      .get("lidar_dilation_px", lidar_dilation_px, 0, 100)
      .get("min_depth", min_depth, 0.0, 100.0)
      .get("remove_masked_ground", remove_masked_ground)
      .get("cluster_step", cluster_step)
      .get("cluster_tolerance", cluster_tolerance, 0.05, 5.0)
      .get("cluster_max_range", cluster_max_range, 1.0, 1000.0)
      .get("cluster_mask_fraction", cluster_mask_fraction, 0.0, 1.0)
      .get("cluster_min_in_image", cluster_min_in_image, 1, 1000000)
      .get("cluster_max_extent", cluster_max_extent, 0.1, 1000.0);
  ConfigReader g = section.section("ground");
  ground.read(g);
}

DynamicFilter::DynamicFilter(const DynamicFilterConfig& config, const KittiCalibration& calibration,
                             cv::Size image_size)
    : config_(config), image_size_(image_size) {
  if (image_size.width <= 0 || image_size.height <= 0) throw Error("DynamicFilter: image size must be positive");
  projection_ = (calibration.P[config.camera] * calibration.T_cam0_velo.matrix()).cast<float>();
}

bool DynamicFilter::projectToPixel(const Eigen::Vector3f& p, int& u, int& v) const {
  const Eigen::Vector3f h = projection_.leftCols<3>() * p + projection_.col(3);
  if (!(h.z() > static_cast<float>(config_.min_depth))) return false;
  const float fu = h.x() / h.z(), fv = h.y() / h.z();
  if (!(fu >= 0.f && fv >= 0.f && fu < static_cast<float>(image_size_.width) && fv < static_cast<float>(image_size_.height)))
    return false;
  u = static_cast<int>(fu);
  v = static_cast<int>(fv);
  return true;
}

cv::Mat DynamicFilter::visualExclusionMask(const InstanceMasks& masks) const {
  if (masks.ids.empty()) return cv::Mat::zeros(image_size_, CV_8UC1);
  if (masks.ids.size() != image_size_ || masks.ids.type() != CV_16UC1)
    throw Error("DynamicFilter: instance mask must be CV_16UC1 of the image size " + std::to_string(image_size_.width) +
                "x" + std::to_string(image_size_.height));
  return masks.binary(config_.visual_dilation_px);
}

DynamicFilterResult DynamicFilter::filter(const PointCloud& scan, const InstanceMasks& masks) const {
  DynamicFilterResult r;
  const size_t n = scan.size();
  r.removal.assign(n, Removal::kKept);
  r.counts.input = n;
  r.visual_exclusion = visualExclusionMask(masks);  // validates the mask size
  if (!masks.moving_points.empty() && masks.moving_points.size() != n)
    throw Error("dynamic filter: the segmenter flagged " + std::to_string(masks.moving_points.size()) +
                " points of a scan of " + std::to_string(n));
  const bool have_flags = masks.hasMovingPoints();
  const bool have_mask = !masks.ids.empty() || have_flags;

  // (b) mask step: project every point, remove those landing on a (slightly dilated) mask.
  Stopwatch watch;
  const cv::Mat lidar_mask = masks.ids.empty() ? cv::Mat() : masks.binary(config_.lidar_dilation_px);
  std::vector<uint8_t> in_image(n, 0);
  std::vector<uint8_t> masked(n, 0);
  for (size_t i = 0; i < n; ++i) {
    int u = 0, v = 0;
    if (!scan.xyz[i].allFinite() || !projectToPixel(scan.xyz[i], u, v)) continue;
    in_image[i] = 1;
    ++r.counts.in_image;
    if (!lidar_mask.empty() && lidar_mask.at<uint8_t>(v, u)) masked[i] = 1;
  }
  r.mask_ms = watch.elapsedMs();

  watch.reset();
  const bool need_ground = have_mask && (config_.cluster_step || !config_.remove_masked_ground);
  const std::vector<uint8_t> ground = need_ground ? classifyGround(scan, config_.ground) : std::vector<uint8_t>(n, 0);
  r.counts.ground = static_cast<size_t>(std::count(ground.begin(), ground.end(), uint8_t{1}));
  r.ground_ms = watch.elapsedMs();

  for (size_t i = 0; i < n; ++i)
    if (masked[i] && (config_.remove_masked_ground || !ground[i])) {
      r.removal[i] = Removal::kMask;
      ++r.counts.mask_removed;
    }
  // (b') points the segmenter flagged (it judged them in 3-D: ground or not, in view or not).
  if (have_flags)
    for (size_t i = 0; i < n; ++i)
      if (masks.moving_points[i] && r.removal[i] == Removal::kKept && scan.xyz[i].allFinite()) {
        r.removal[i] = Removal::kPointFlag;
        ++r.counts.flag_removed;
        masked[i] = 1;  // a seed of (c)
        in_image[i] = 1;  // counts as seen: (c) then also reaches clusters outside the image
      }

  // (c) cluster step: grow clusters from masked non-ground points over all non-ground points.
  watch.reset();
  if (have_mask && config_.cluster_step && r.counts.mask_removed + r.counts.flag_removed > 0) {
    // Only clusters that contain a masked point matter, and those are rejected when wider than
    // cluster_max_extent; so points farther than that from every seed (in xy) can be left out:
    // a cluster cut there still spans at least cluster_max_extent and is rejected as before.
    const float max_r2 = static_cast<float>(config_.cluster_max_range * config_.cluster_max_range);
    const float extent = static_cast<float>(config_.cluster_max_extent);
    Eigen::Vector2f seed_lo = Eigen::Vector2f::Constant(std::numeric_limits<float>::max()), seed_hi = -seed_lo;
    for (size_t i = 0; i < n; ++i)
      if (masked[i] && !ground[i] && scan.xyz[i].squaredNorm() <= max_r2) {
        seed_lo = seed_lo.cwiseMin(scan.xyz[i].head<2>());
        seed_hi = seed_hi.cwiseMax(scan.xyz[i].head<2>());
      }
    seed_lo.array() -= extent;
    seed_hi.array() += extent;
    std::vector<uint32_t> candidates, seeds;
    candidates.reserve(n);
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector3f& p = scan.xyz[i];
      if (ground[i] || !p.allFinite() || p.squaredNorm() > max_r2) continue;
      if (p.x() < seed_lo.x() || p.y() < seed_lo.y() || p.x() > seed_hi.x() || p.y() > seed_hi.y()) continue;
      candidates.push_back(static_cast<uint32_t>(i));
      if (masked[i]) seeds.push_back(static_cast<uint32_t>(i));
    }
    const VoxelClusterer clusterer(scan.xyz, candidates, config_.cluster_tolerance);
    for (const std::vector<uint32_t>& cluster : clusterer.clustersOf(seeds)) {
      ++r.counts.clusters_tested;
      size_t visible = 0, hit = 0;
      Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
      for (uint32_t i : cluster) {
        visible += in_image[i];
        hit += masked[i];
        lo = lo.cwiseMin(scan.xyz[i]);
        hi = hi.cwiseMax(scan.xyz[i]);
      }
      const bool small = (hi - lo).head<2>().maxCoeff() < extent;
      if (!small || visible < static_cast<size_t>(config_.cluster_min_in_image) ||
          static_cast<double>(hit) < config_.cluster_mask_fraction * static_cast<double>(visible))
        continue;
      ++r.counts.clusters_removed;
      for (uint32_t i : cluster)
        if (r.removal[i] == Removal::kKept) {
          r.removal[i] = Removal::kCluster;
          ++r.counts.cluster_removed;
        }
    }
  }
  r.cluster_ms = watch.elapsedMs();

  // (d) split.
  const size_t removed = r.counts.removed();
  r.kept.reserve(n - removed);
  r.removed.reserve(removed);
  const bool labels = scan.hasLabels();
  for (size_t i = 0; i < n; ++i) {
    PointCloud& dst = r.removal[i] == Removal::kKept ? r.kept : r.removed;
    dst.push(scan.xyz[i], i < scan.intensity.size() ? scan.intensity[i] : 0.f);
    if (labels) dst.label.push_back(scan.label[i]);
  }
  r.removed.dynamic.assign(r.removed.size(), 1);
  return r;
}

void markDynamic(PointCloud& scan, const DynamicFilterResult& result) {
  if (result.removal.size() != scan.size()) throw Error("markDynamic: result does not belong to this scan");
  scan.dynamic.resize(scan.size());
  for (size_t i = 0; i < scan.size(); ++i) scan.dynamic[i] = result.removal[i] == Removal::kKept ? 0 : 1;
}

}  // namespace riw::slam
