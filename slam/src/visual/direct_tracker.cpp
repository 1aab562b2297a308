#include <riw/core/error.hpp>
#include <riw/core/timing.hpp>
#include <riw/slam/visual/direct_tracker.hpp>

#include <algorithm>

namespace riw::visual {

void DirectTrackerConfig::read(ConfigReader& section) {
  section.get("pyramid_levels", pyramid_levels, 1, 8)
      .get("window_size", window_size, 1, 32)
      .get("window_coarsest_level", window_coarsest_level, 0, 8)
      .get("max_prediction_deviation_m", max_prediction_deviation_m, 0.0, 1e6)
      .get("max_prediction_deviation_deg", max_prediction_deviation_deg, 0.0, 180.0);
  ConfigReader depth_section = section.section("depth");
  depth.read(depth_section);
  ConfigReader selection_section = section.section("selection");
  selection.read(selection_section);
  ConfigReader alignment_section = section.section("alignment");
  alignment.read(alignment_section);
}

DirectTracker::DirectTracker(const PinholeCamera& camera, const SE3& T_cam_lidar, DirectTrackerConfig config)
    : camera_(camera), T_cam_lidar_(T_cam_lidar), config_(std::move(config)) {
  if (camera_.width <= 0 || camera_.height <= 0) throw Error("visual: the tracker's camera needs an image size");
  if (config_.pyramid_levels < 1) throw Error("visual: pyramid_levels must be >= 1");
  if (config_.window_size < 1) throw Error("visual: window_size must be >= 1");
}

DirectTracker DirectTracker::forKitti(const KittiCalibration& calib, cv::Size image_size, DirectTrackerConfig config) {
  return DirectTracker(calib.camera(2, image_size.width, image_size.height), calib.T_cam_velo(2), std::move(config));
}

void DirectTracker::checkImage(const cv::Mat& image) const {
  if (image.empty()) throw Error("visual: empty image");
  if (image.cols != camera_.width || image.rows != camera_.height)
    throw Error("visual: image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                ", the camera expects " + std::to_string(camera_.width) + "x" + std::to_string(camera_.height));
}

const Keyframe& DirectTracker::pushKeyframe(const cv::Mat& image, const cv::Mat& depth, const cv::Mat& exclusion_mask,
                                            const SE3& T_world_kf) {
  checkImage(image);
  const ImagePyramid pyramid(image, config_.pyramid_levels);
  auto kf = std::make_shared<Keyframe>();
  kf->id = next_id_++;
  kf->T_world_kf = T_world_kf;
  kf->points = makeKeyframePoints(pyramid, camera_, selectPoints(pyramid, depth, exclusion_mask, config_.selection));
  kf->image_size = image.size();
  window_.push_back(kf);
  while (window_.size() > static_cast<size_t>(config_.window_size)) window_.pop_front();
  return *kf;
}

const Keyframe& DirectTracker::setKeyframe(const cv::Mat& image, const cv::Mat& depth, const cv::Mat& exclusion_mask,
                                           const std::optional<SE3>& T_world_kf) {
  const Keyframe& kf = pushKeyframe(image, depth, exclusion_mask, T_world_kf ? *T_world_kf : last_pose_.value_or(SE3()));
  // The keyframe is the latest frame: its (possibly refined) pose is the motion model's newest.
  if (motion_.empty()) motion_.update(kf.T_world_kf);
  else motion_.correctLatest(kf.T_world_kf);
  last_pose_ = kf.T_world_kf;
  return kf;
}

const Keyframe& DirectTracker::addKeyframe(const cv::Mat& image, const PointCloud& scan, const cv::Mat& exclusion_mask,
                                           const SE3& T_world_kf) {
  checkImage(image);
  return pushKeyframe(image, projectScanToDepth(scan, T_cam_lidar_, camera_, config_.depth), exclusion_mask, T_world_kf);
}

void DirectTracker::setMotion(const SE3& T_world_prev, const SE3& T_world_last) {
  motion_.reset();
  motion_.update(T_world_prev);
  motion_.update(T_world_last);
  last_pose_ = T_world_last;
}

void DirectTracker::correctWorld(const SE3& correction) {
  motion_.transform(correction);
  if (last_pose_) last_pose_ = correction * *last_pose_;
}

const Keyframe& DirectTracker::setKeyframe(const cv::Mat& image, const PointCloud& scan, const cv::Mat& exclusion_mask,
                                           const std::optional<SE3>& T_world_kf) {
  checkImage(image);
  return setKeyframe(image, projectScanToDepth(scan, T_cam_lidar_, camera_, config_.depth), exclusion_mask, T_world_kf);
}

bool DirectTracker::refreshKeyframe(size_t keyframe_id, const cv::Mat& image, const PointCloud& scan,
                                    const cv::Mat& exclusion_mask, const SE3& T_world_kf) {
  checkImage(image);
  for (auto& kf : window_) {
    if (kf->id != keyframe_id) continue;
    const ImagePyramid pyramid(image, config_.pyramid_levels);
    const cv::Mat depth = projectScanToDepth(scan, T_cam_lidar_, camera_, config_.depth);
    auto fresh = std::make_shared<Keyframe>(*kf);  // tracking results may still refer to the old one
    fresh->T_world_kf = T_world_kf;
    fresh->points = makeKeyframePoints(pyramid, camera_, selectPoints(pyramid, depth, exclusion_mask, config_.selection));
    kf = fresh;
    return true;
  }
  return false;
}

const Keyframe& DirectTracker::keyframe() const {
  if (window_.empty()) throw Error("visual: no keyframe set");
  return *window_.back();
}

TrackingResult DirectTracker::track(const cv::Mat& image, const SE3& T_cur_kf_guess) {
  const Stopwatch watch;
  const Keyframe& kf = keyframe();
  checkImage(image);
  last_frame_.assign(image, config_.pyramid_levels);
  const AlignmentReference ref{&kf.points, SE3(), AffineBrightness{}};
  const AlignmentResult a = alignDirect(last_frame_, camera_, {ref}, T_cur_kf_guess, config_.alignment);
  TrackingResult r;
  r.ok = a.ok;
  r.T_cur_kf = a.T_cur_anchor;
  r.T_world_cur = kf.T_world_kf * a.T_cur_anchor.inverse();
  r.affine = a.affine.front();
  r.stats = a.stats;
  r.iterations = a.iterations;
  r.keyframe_id = kf.id;
  if (!r.ok) keepPrediction(r, T_cur_kf_guess, "too few inliers");
  motion_.update(r.T_world_cur);
  last_pose_ = r.T_world_cur;
  r.time_ms = watch.elapsedMs();
  return r;
}

void DirectTracker::keepPrediction(TrackingResult& r, const SE3& T_cur_kf_guess, const std::string& why) const {
  // A failed track keeps the motion model going with its own prediction.
  r.ok = false;
  r.failure = why;
  r.T_cur_kf = T_cur_kf_guess;
  r.T_world_cur = keyframe().T_world_kf * T_cur_kf_guess.inverse();
}

TrackingResult DirectTracker::track(const cv::Mat& image) {
  const Keyframe& kf = keyframe();
  const SE3 T_world_guess = motion_.predict();
  const SE3 T_cur_kf_guess = T_world_guess.inverse() * kf.T_world_kf;
  const bool has_velocity = motion_.hasVelocity();  // before track() adds this frame
  TrackingResult r = track(image, T_cur_kf_guess);
  // A vehicle's velocity changes little in one frame: an estimate far from the constant-velocity
  // prediction is a wrong basin (a lead car moving with us, a crossing bus), not motion.
  const SE3 deviation = T_world_guess.inverse() * r.T_world_cur;
  const double dev_m = deviation.translation().norm(), dev_deg = rotationAngle(deviation.rotation()) * 180.0 / M_PI;
  if (r.ok && has_velocity &&
      (dev_m > config_.max_prediction_deviation_m || dev_deg > config_.max_prediction_deviation_deg)) {
    keepPrediction(r, T_cur_kf_guess,
                   "estimate " + std::to_string(dev_m) + " m / " + std::to_string(dev_deg) + " deg off the prediction");
    motion_.correctLatest(r.T_world_cur);
    last_pose_ = r.T_world_cur;
  }
  return r;
}

WindowRefinement DirectTracker::refineWithWindow(const SE3& T_world_cur_guess) {
  const Stopwatch watch;
  if (window_.empty()) throw Error("visual: no keyframe set");
  if (last_frame_.empty()) throw Error("visual: window refinement needs a tracked frame");
  std::vector<AlignmentReference> refs;
  WindowRefinement w;
  for (const auto& kf : window_) {
    refs.push_back({&kf->points, kf->T_world_kf, AffineBrightness{}});
    w.keyframe_ids.push_back(kf->id);
  }
  DirectAlignmentConfig cfg = config_.alignment;
  cfg.coarsest_level = std::min(config_.window_coarsest_level, last_frame_.levels() - 1);
  // The optimised pose is T_cur_world; each keyframe enters through its fixed T_world_kf.
  const AlignmentResult a = alignDirect(last_frame_, camera_, refs, T_world_cur_guess.inverse(), cfg);
  w.ok = a.ok;
  w.T_world_cur = a.T_cur_anchor.inverse();
  w.affine = a.affine;
  w.per_keyframe = a.per_reference;
  w.stats = a.stats;
  w.iterations = a.iterations;
  if (w.ok) {
    motion_.correctLatest(w.T_world_cur);
    last_pose_ = w.T_world_cur;
  }
  w.time_ms = watch.elapsedMs();
  return w;
}

bool DirectTracker::setKeyframePose(size_t keyframe_id, const SE3& T_world_kf) {
  for (auto& kf : window_)
    if (kf->id == keyframe_id) {
      kf->T_world_kf = T_world_kf;
      return true;
    }
  return false;
}

}  // namespace riw::visual
