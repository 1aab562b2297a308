#include <riw/core/error.hpp>
#include <riw/lidar_motion/lidar_motion_segmenter.hpp>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

namespace riw::lidar_motion {

namespace {

double parseNumber(const std::string& key, const std::string& value) {
  size_t used = 0;
  double v = 0;
  try {
    v = std::stod(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != value.size() || value.empty() || !std::isfinite(v))
    throw Error("lidar-motion segmenter option '" + key + "': not a number: '" + value + "'");
  return v;
}

size_t parseCount(const std::string& key, const std::string& value) {
  const double v = parseNumber(key, value);
  if (v < 0 || v != std::floor(v) || v > 1e12)
    throw Error("lidar-motion segmenter option '" + key + "': not a count: '" + value + "'");
  return static_cast<size_t>(v);
}

int parseIterations(const std::string& key, const std::string& value) {
  const size_t n = parseCount(key, value);
  if (n > 100) throw Error("lidar-motion segmenter option '" + key + "': at most 100 iterations, got '" + value + "'");
  return static_cast<int>(n);
}

bool parseBool(const std::string& key, const std::string& value) {
  if (value != "true" && value != "false")
    throw Error("lidar-motion segmenter option '" + key + "': expected true or false, got '" + value + "'");
  return value == "true";
}

/// "3,6,10" -> {3, 6, 10}; "none" -> {}.
std::vector<int> parseOffsets(const std::string& key, const std::string& value) {
  std::vector<int> offsets;
  if (value == "none") return offsets;
  std::stringstream items(value);
  std::string item;
  while (std::getline(items, item, ',')) {
    const size_t n = parseCount(key, item);
    if (n < 2 || n > 100)
      throw Error("lidar-motion segmenter option '" + key + "': offsets are 2..100 frames (1 is t-1 itself), got '" + item + "'");
    offsets.push_back(static_cast<int>(n));
  }
  if (offsets.empty()) throw Error("lidar-motion segmenter option '" + key + "': expected offsets like 3,6,10 or none");
  return offsets;
}

}  // namespace

// Without any prediction (the first frames) the k-d tree ICP starts from motions along the
// driving axis too, as far as a car drives in a frame at highway speed, and keeps the start that
// matches most points: from "no motion", ICP does not converge beyond about a metre, and
// projective pairing even less.
SE3 neighbourPose(const NeighbourImage& neighbour, const std::vector<Eigen::Vector3f>& source, const PointCloud& scan_t,
                  std::optional<AlignmentTarget>& target, const std::optional<SE3>& given_T_t_n,
                  const std::optional<SE3>& fallback_T_t_n, const LidarMotionSegmenterConfig& config) {
  using Refine = LidarMotionSegmenterConfig::Refine;
  const std::optional<SE3> start = given_T_t_n ? given_T_t_n : fallback_T_t_n;
  const SE3 initial = start.value_or(SE3());
  if (config.refine_poses == Refine::kNever || (config.refine_poses == Refine::kAuto && given_T_t_n))
    return initial.inverse();
  if (start) {
    const ScanAlignment a = alignToImage(source, neighbour, start->inverse(), config.alignment);
    return a.ok ? a.T_target_source : start->inverse();
  }
  std::vector<SE3> starts{initial};
  for (double x : {-3.0, -1.5, 1.5, 3.0}) starts.emplace_back(Eigen::Quaterniond::Identity(), Eigen::Vector3d(x, 0, 0));
  std::optional<ScanAlignment> best;
  if (!target) target.emplace(scan_t, config.alignment);  // scan t's planes serve both neighbours
  for (const SE3& s : starts) {
    const ScanAlignment a = target->align(neighbour.scan(), s);
    if (a.ok && (!best || a.matches > best->matches)) best = a;
  }
  return (best ? best->T_target_source : initial).inverse();
}

ScanMotionConfig LidarMotionSegmenterConfig::onlineMotionConfig() {
  ScanMotionConfig c;
  c.shift_test = true;
  return c;
}

LidarMotionSegmenterConfig lidarMotionConfigFromOptions(const SegmenterOptions& options) {
  LidarMotionSegmenterConfig c;
  for (const auto& [key, value] : options) {
    if (key == "refine_poses") {
      using Refine = LidarMotionSegmenterConfig::Refine;
      if (value == "auto") c.refine_poses = Refine::kAuto;
      else if (value == "always") c.refine_poses = Refine::kAlways;
      else if (value == "never") c.refine_poses = Refine::kNever;
      else throw Error("lidar-motion segmenter option 'refine_poses': expected auto, always or never, got '" + value + "'");
    } else if (key == "max_range") {
      c.motion.max_range = parseNumber(key, value);
    } else if (key == "min_flagged_share") {
      c.motion.min_flagged_share = parseNumber(key, value);
    } else if (key == "min_flagged_points") {
      c.motion.min_flagged_points = parseCount(key, value);
    } else if (key == "person_min_extent") {
      c.motion.person_min_extent = parseNumber(key, value);
    } else if (key == "person_min_height") {
      c.motion.person_min_height = parseNumber(key, value);
    } else if (key == "person_min_flagged_share") {
      c.motion.person_min_flagged_share = parseNumber(key, value);
    } else if (key == "person_max_height") {
      c.motion.person_max_height = parseNumber(key, value);
    } else if (key == "min_height") {
      c.motion.min_height = parseNumber(key, value);
    } else if (key == "min_cluster_points") {
      c.motion.min_cluster_points = parseCount(key, value);
    } else if (key == "see_through_margin") {
      c.motion.see_through_margin = parseNumber(key, value);
    } else if (key == "image_masks") {
      c.image_masks = parseBool(key, value);
    } else if (key == "shift_test") {
      c.motion.shift_test = parseBool(key, value);
    } else if (key == "icp_iterations") {
      c.projective.max_iterations = parseIterations(key, value);
    } else if (key == "far_icp_iterations") {
      c.far_icp_iterations = parseIterations(key, value);
    } else if (key == "track_frames") {
      c.track_frames = static_cast<int>(parseCount(key, value));
      if (c.track_frames > 100) throw Error("lidar-motion segmenter option 'track_frames': at most 100, got '" + value + "'");
    } else if (key == "far_offsets") {
      c.far_offsets = parseOffsets(key, value);
    } else if (key == "mask_point_radius") {
      c.mask_point_radius = static_cast<int>(parseCount(key, value));
    }
    // Other keys are ignored, as by every segmenter: compare passes its unprefixed options to all.
  }
  return c;
}

LidarMotionSegmenter::LidarMotionSegmenter(LidarMotionSegmenterConfig config)
    : config_(std::move(config)),
      next_image_(config_.motion.range_image, config_.projective),
      previous_image_(config_.motion.range_image, config_.projective),
      store_(config_.motion.range_image, config_.projective) {}

SegmenterNeeds LidarMotionSegmenter::needs() const {
  SegmenterNeeds n;
  n.neighbour_scans = true;
  return n;
}

bool LidarMotionSegmenter::refines(const std::optional<SE3>& given) const {
  using Refine = LidarMotionSegmenterConfig::Refine;
  return config_.refine_poses == Refine::kAlways || (config_.refine_poses == Refine::kAuto && !given);
}

InstanceMasks LidarMotionSegmenter::segment(const cv::Mat& image_t, const cv::Mat&, const SegmentationContext& ctx) {
  if (!ctx.scan) throw Error("lidar-motion segmenter: the context has no scan of frame t");
  if (!ctx.next_scan && !ctx.previous_scan)
    throw Error("lidar-motion segmenter: the context has neither neighbour scan (frames t-1, t+1)");
  const PointCloud& scan = *ctx.scan;
  // With a frame index the scans are kept (scan_store.hpp); without one, each call builds its own.
  ScanStore::Entry* self = nullptr;
  if (ctx.frame) {
    if (last_frame_ && *last_frame_ >= *ctx.frame) store_.clear();  // another pass, or frames out of order
    last_frame_ = ctx.frame;
    self = &store_.hold(*ctx.frame, scan);
  }
  std::vector<NeighbourScan> neighbours;
  // Each neighbour's range image serves its ICP and its see-through test; scan t's points are
  // the ICP's source (none needed when no pose is refined).
  const std::vector<Eigen::Vector3f> source =
      config_.refine_poses == LidarMotionSegmenterConfig::Refine::kNever
          ? std::vector<Eigen::Vector3f>{}
          : usablePoints(scan, config_.alignment.min_range, config_.alignment.max_range, config_.alignment.source_voxel);
  std::optional<AlignmentTarget> target;  // built when a neighbour has no predicted pose
  const std::optional<SE3> predicted = last_T_t_t1_;
  if (ctx.next_scan) {
    NeighbourImage* image = &next_image_;
    ScanStore::Entry* next = ctx.frame ? &store_.hold(*ctx.frame + 1, *ctx.next_scan) : nullptr;
    if (next) image = &store_.image(*next);
    else next_image_.reset(*ctx.next_scan);
    const SE3 T_t1_t = neighbourPose(*image, source, scan, target, ctx.T_t_t1, predicted, config_);
    last_T_t_t1_ = T_t1_t.inverse();
    if (next && refines(ctx.T_t_t1)) next->T_this_previous = T_t1_t;  // keyframe t+1's previous pose
    neighbours.push_back({&image->scan(), T_t1_t, 1.0, &image->nearestRanges(config_.motion.min_filter_half_window),
                          next ? &next->index : nullptr});
    // Frames t+2, ... (the caller's lookahead): each from the caller's pose or at the velocity
    // of the one before, refined as the near ones. Kept by frame like t+1 (they need the index).
    SE3 T_t_last = T_t1_t.inverse(), step = T_t1_t.inverse();
    for (size_t k = 0; ctx.frame && k < ctx.later_scans.size(); ++k) {
      if (!ctx.later_scans[k]) break;
      ScanStore::Entry& later = store_.hold(*ctx.frame + 2 + k, *ctx.later_scans[k]);
      const NeighbourImage& later_image = store_.image(later);
      const std::optional<SE3> given = k < ctx.T_t_later.size() ? std::optional<SE3>(ctx.T_t_later[k]) : std::nullopt;
      const SE3 T_k_t = neighbourPose(later_image, source, scan, target, given, T_t_last * step, config_);
      step = T_t_last.inverse() * T_k_t.inverse();
      T_t_last = T_k_t.inverse();
      neighbours.push_back({&later_image.scan(), T_k_t, static_cast<double>(2 + k),
                            &later_image.nearestRanges(config_.motion.min_filter_half_window), &later.index});
    }
  }
  std::optional<SE3> T_tm1_t;
  if (ctx.previous_scan) {
    // Without a next scan the last motion is still the best guess for t-1 -> t.
    std::optional<SE3> previous_guess;
    if (predicted) previous_guess = predicted->inverse();
    NeighbourImage* image = &previous_image_;
    bool kept = false;
    ScanStore::Entry* previous = self && *ctx.frame > 0 ? &store_.hold(*ctx.frame - 1, *ctx.previous_scan, &kept) : nullptr;
    if (previous) image = &store_.image(*previous);
    else previous_image_.reset(*ctx.previous_scan);
    // Keyframe t-1 refined the same relative pose against scan t's image: no second ICP.
    if (kept && self->T_this_previous && refines(ctx.T_t_tm1)) T_tm1_t = self->T_this_previous->inverse();
    else T_tm1_t = neighbourPose(*image, source, scan, target, ctx.T_t_tm1, previous_guess, config_);
    if (!ctx.next_scan) last_T_t_t1_ = *T_tm1_t;
    neighbours.push_back({&image->scan(), *T_tm1_t, -1.0, &image->nearestRanges(config_.motion.min_filter_half_window),
                          previous ? &previous->index : nullptr});
  }
  const std::optional<SE3> T_world_t = worldPose(ctx, T_tm1_t);
  if (T_world_t)
    for (const NeighbourScan& n : farNeighbours(*ctx.frame, *T_world_t, source, refines(ctx.T_world_t)))
      neighbours.push_back(n);
  const std::vector<Eigen::Vector3f> recent = T_world_t ? recentlyMoving(*ctx.frame, *T_world_t) : std::vector<Eigen::Vector3f>{};
  const ScanMotion motion = detectMovingClusters(scan, neighbours, config_.motion, recent);
  if (self) retire(*ctx.frame, *self, T_world_t, motion);
  InstanceMasks masks;
  if (config_.image_masks && ctx.calib && !image_t.empty())
    masks = clusterMasks(scan, motion, *ctx.calib, image_t.size(), config_);
  else if (!image_t.empty()) masks.ids = cv::Mat::zeros(image_t.size(), CV_16UC1);
  masks.moving_points = motion.moving;
  return masks;
}

std::optional<SE3> LidarMotionSegmenter::worldPose(const SegmentationContext& ctx, const std::optional<SE3>& T_tm1_t) {
  if (!ctx.frame || config_.far_offsets.empty()) return std::nullopt;
  if (ctx.T_world_t) return ctx.T_world_t;
  const size_t t = *ctx.frame;
  const ScanStore::Entry* previous = t > 0 ? store_.find(t - 1) : nullptr;
  if (previous && previous->T_world && T_tm1_t) return *previous->T_world * *T_tm1_t;
  // A gap the segmenter cannot chain over: a new world starts at frame t.
  for (auto& [frame, entry] : store_.entries()) entry.T_world.reset();
  return SE3();
}

std::vector<NeighbourScan> LidarMotionSegmenter::farNeighbours(size_t t, const SE3& T_world_t,
                                                               const std::vector<Eigen::Vector3f>& source, bool refine) {
  std::vector<NeighbourScan> far;
  std::vector<const ScanStore::Entry*> used;
  for (int offset : config_.far_offsets) {
    ScanStore::Entry* best = nullptr;
    size_t best_frame = 0;
    long best_gap = config_.far_tolerance;
    // Oldest first, so a tie goes to the newer keyframe and leaves the older for a larger offset.
    for (auto& [frame, k] : store_.entries()) {
      if (!k.T_world || frame + 1 >= t || std::find(used.begin(), used.end(), &k) != used.end()) continue;  // t-1 is near
      const long gap = std::labs(static_cast<long>(t - frame) - offset);
      if (gap <= best_gap) best_gap = gap, best = &k, best_frame = frame;
    }
    if (!best) continue;
    used.push_back(best);
    const NeighbourImage& image = store_.image(*best);
    SE3 T_k_t = best->T_world->inverse() * T_world_t;
    if (refine && !source.empty() && config_.far_icp_iterations > 0) {
      const ScanAlignment a = alignToImage(source, image, T_k_t, config_.alignment, config_.far_icp_iterations);
      if (a.ok) T_k_t = a.T_target_source;
    }
    far.push_back({&best->scan, T_k_t, -static_cast<double>(t - best_frame),
                   &image.nearestRanges(config_.motion.min_filter_half_window), &best->index});
  }
  return far;
}

std::vector<Eigen::Vector3f> LidarMotionSegmenter::recentlyMoving(size_t t, const SE3& T_world_t) {
  std::vector<Eigen::Vector3f> out;
  for (auto it = store_.entries().rbegin(); it != store_.entries().rend(); ++it) {
    const auto& [frame, k] = *it;
    if (frame >= t) continue;
    if (frame + static_cast<size_t>(std::max(0, config_.track_frames)) < t) break;
    if (!k.T_world || k.moving.empty()) continue;
    const SE3 T_t_k = T_world_t.inverse() * *k.T_world;
    const Eigen::Matrix3f R = T_t_k.rotation().cast<float>();
    const Eigen::Vector3f shift = T_t_k.translation().cast<float>();
    for (const Eigen::Vector3f& p : k.moving) out.push_back(R * p + shift);
    break;
  }
  return out;
}

void LidarMotionSegmenter::retire(size_t t, ScanStore::Entry& self, const std::optional<SE3>& T_world_t,
                                  const ScanMotion& motion) {
  if (T_world_t) self.T_world = T_world_t;
  self.moving.clear();
  for (size_t c = 0; c < motion.clusters.size(); ++c)
    if (!motion.tracked[c])
      for (uint32_t i : motion.clusters[c]) self.moving.push_back(self.scan.xyz[i]);
  const size_t oldest = config_.far_offsets.empty()
                            ? 0
                            : static_cast<size_t>(*std::max_element(config_.far_offsets.begin(), config_.far_offsets.end()) +
                                                  config_.far_tolerance);
  // Frame t stays: keyframe t+1's previous scan.
  if (t > oldest) store_.dropBefore(t - oldest);
}

InstanceMasks clusterMasks(const PointCloud& scan, const ScanMotion& motion, const KittiCalibration& calib, cv::Size size,
                           const LidarMotionSegmenterConfig& config) {
  InstanceMasks masks;
  masks.ids = cv::Mat::zeros(size, CV_16UC1);
  // Mean range per cluster: draw the farthest first so nearer cars cover what they hide.
  std::vector<double> range(motion.clusters.size(), 0.0);
  for (size_t c = 0; c < motion.clusters.size(); ++c) {
    for (uint32_t i : motion.clusters[c]) range[c] += scan.xyz[i].norm();
    range[c] /= std::max<size_t>(1, motion.clusters[c].size());
  }
  std::vector<size_t> order(motion.clusters.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return range[a] > range[b]; });
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(config.mask_closing, config.mask_closing));
  for (size_t c : order) {
    std::vector<cv::Point> pixels;
    for (uint32_t i : motion.clusters[c]) {
      const auto uv = calib.projectVelodyne(2, scan.xyz[i].cast<double>());
      if (!uv) continue;
      const cv::Point px(static_cast<int>(std::lround((*uv)(0))), static_cast<int>(std::lround((*uv)(1))));
      if (px.x >= 0 && px.y >= 0 && px.x < size.width && px.y < size.height) pixels.push_back(px);
    }
    if (pixels.size() < config.min_mask_points) continue;
    // Drawn and closed in the cluster's box, padded so that the closing (a dilation, then an
    // erosion, each reaching one kernel radius) gives what it gives on the whole image.
    const cv::Rect box = cv::boundingRect(pixels);
    const int pad = config.mask_point_radius + config.mask_closing + 1;
    const cv::Rect roi = cv::Rect(box.x - pad, box.y - pad, box.width + 2 * pad, box.height + 2 * pad) & cv::Rect({}, size);
    cv::Mat canvas = cv::Mat::zeros(roi.size(), CV_8UC1);
    for (const cv::Point& px : pixels)
      cv::circle(canvas, px - roi.tl(), config.mask_point_radius, cv::Scalar(255), cv::FILLED);
    cv::morphologyEx(canvas, canvas, cv::MORPH_CLOSE, kernel);
    const auto id = static_cast<uint16_t>(c + 1);
    masks.ids(roi).setTo(cv::Scalar(id), canvas);
    masks.scores[id] = c < motion.scores.size() ? motion.scores[c] : 1.0f;
  }
  // A cluster drawn over entirely by nearer ones has no pixel left: drop its score.
  for (auto it = masks.scores.begin(); it != masks.scores.end();) {
    if (cv::countNonZero(masks.ids == it->first) == 0) it = masks.scores.erase(it);
    else ++it;
  }
  return masks;
}

void registerSegmenters(SegmenterRegistry& registry) {
  registry.add("lidar-motion", [](const SegmenterOptions& o) {
    return std::make_unique<LidarMotionSegmenter>(lidarMotionConfigFromOptions(o));
  });
}

}  // namespace riw::lidar_motion
