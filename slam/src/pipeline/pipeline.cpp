#include <riw/core/error.hpp>
#include <riw/slam/pipeline/async_segmenter.hpp>
#include <riw/slam/pipeline/background_worker.hpp>
#include <riw/slam/pipeline/fusion_scheduler.hpp>
#include <riw/slam/pipeline/keyframe_pose_graph.hpp>
#include <riw/slam/pipeline/keyframe_queue.hpp>
#include <riw/slam/pipeline/motion_bootstrap.hpp>
#include <riw/slam/lidar/preprocess.hpp>
#include <riw/slam/map/transform_cloud.hpp>
#include <riw/slam/pipeline/pipeline.hpp>
#include <riw/slam/pipeline/thread_priority.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <map>
#include <mutex>
#include <optional>

namespace riw::slam {

PipelineMode parsePipelineMode(const std::string& name) {
  if (name == "visual-lidar") return PipelineMode::kVisualLidar;
  if (name == "lidar") return PipelineMode::kLidar;
  throw Error("unknown mode '" + name + "' (known: visual-lidar, lidar)");
}

std::string pipelineModeName(PipelineMode mode) { return mode == PipelineMode::kLidar ? "lidar" : "visual-lidar"; }

SegmentationPolicy parseSegmentationPolicy(const std::string& name) {
  if (name == "wait") return SegmentationPolicy::kWait;
  if (name == "async") return SegmentationPolicy::kAsync;
  throw Error("unknown segmentation_policy '" + name + "' (known: wait, async)");
}

std::string segmentationPolicyName(SegmentationPolicy policy) {
  return policy == SegmentationPolicy::kWait ? "wait" : "async";
}

PipelineConfig PipelineConfig::fromConfig(ConfigReader& root) {
  PipelineConfig c;
  std::string mode = pipelineModeName(c.mode);
  root.getChoice("mode", mode, {"lidar", "visual-lidar"});
  c.mode = parsePipelineMode(mode);
  root.get("fuse_map", c.fuse_map);
  root.get("fusion_min_distance", c.fusion_min_distance, 0.0, 1000.0);
  root.get("visibility_min_distance", c.visibility_min_distance, 0.0, 1000.0);
  root.get("window_refinement", c.window_refinement);
  std::string policy = segmentationPolicyName(c.segmentation_policy);
  root.getChoice("segmentation_policy", policy, {"wait", "async"});
  c.segmentation_policy = parseSegmentationPolicy(policy);
  root.get("max_segmentation_lag", c.max_segmentation_lag, 0, 1000);
  root.get("segmentation_lookahead", c.segmentation_lookahead, 1, 10);
  root.get("max_mask_wait_ms", c.max_mask_wait_ms, 0.0, 1e6);
  root.get("max_mask_lag", c.max_mask_lag, 0, 1000);
  root.get("fusion_niceness", c.fusion_niceness, 0, 19);
  root.get("segmentation_niceness", c.segmentation_niceness, 0, 19);
  root.get("deterministic_masks", c.deterministic_masks);
  root.get("oracle_full_scan", c.oracle_full_scan);
  root.get("hypothesis_disagreement_m", c.hypothesis_disagreement_m, 0.0, 1000.0);
  root.get("keyframe_plane_voxel", c.keyframe_plane_voxel, 0.0, 10.0);
  c.lidar = lidar::LidarOdometryConfig::fromConfig(root.section("lidar"));
  ConfigReader visual = root.section("visual");
  c.visual.read(visual);
  ConfigReader keyframes = root.section("keyframes");
  c.keyframes.read(keyframes);
  ConfigReader dynamic = root.section("dynamic");
  c.dynamic.read(dynamic);
  ConfigReader fusion = root.section("fusion");
  c.fusion.read(fusion);
  return c;
}

namespace {
/// LiDAR registers only keyframes in visual-lidar mode: it can afford denser planar features.
lidar::LidarOdometryConfig lidarConfigFor(const PipelineConfig& c) {
  lidar::LidarOdometryConfig l = c.lidar;
  if (c.mode == PipelineMode::kVisualLidar && c.keyframe_plane_voxel > 0) l.plane_voxel = c.keyframe_plane_voxel;
  return l;
}

/// Splits a scan by its dynamic flags (no flags: everything is static).
void splitByDynamic(const PointCloud& scan, PointCloud& kept, PointCloud& removed) {
  for (size_t i = 0; i < scan.size(); ++i) {
    const bool dynamic = i < scan.dynamic.size() && scan.dynamic[i];
    (dynamic ? removed : kept).push(scan, i);
  }
}

void append(PointCloud& dst, const PointCloud& src) {
  dst.xyz.insert(dst.xyz.end(), src.xyz.begin(), src.xyz.end());
  dst.intensity.insert(dst.intensity.end(), src.intensity.begin(), src.intensity.end());
  if (src.hasLabels() && dst.label.size() + src.size() == dst.xyz.size())
    dst.label.insert(dst.label.end(), src.label.begin(), src.label.end());
  else dst.label.clear();
}
}  // namespace

struct Pipeline::Impl {
  PipelineConfig config;
  KittiCalibration calib;
  cv::Size image_size;
  SE3 T_cam2_velo, T_velo_cam2;
  lidar::LidarOdometry lidar;
  std::shared_ptr<const PointCloud> first_scan;  // until the second frame's motion bootstrap
  // The last frame's scan (a copy, kept only for a segmenter that needs the neighbour scans).
  std::shared_ptr<const PointCloud> last_scan;
  std::optional<size_t> last_scan_frame;
  std::optional<DynamicFilter> dynamic;  // visual-lidar mode (it needs the image size)
  std::unique_ptr<visual::DirectTracker> tracker;
  visual::KeyframeSelector selector;
  std::unique_ptr<AsyncSegmenter> segmenter;
  bool oracle = false;

  KeyframePoseGraph graph;
  std::map<size_t, size_t> tracker_kf_frame;  // tracker keyframe id -> frame
  KeyframeQueue pending;                      // keyframes waiting for their masks, oldest first
  FusionScheduler fusion_schedule;

  std::unique_ptr<MapFusion> fusion;
  std::unique_ptr<BackgroundWorker> worker;
  std::mutex background_mutex;
  StageTimings timings, background;
  std::vector<FrameReport> frames;
  std::vector<KeyframeReport> keyframes;
  PointCloud removed_world;
  std::function<void(size_t, const PointCloud&, const SE3&)> scan_sink;
  KeyframeObserver observer;
  bool finished = false;

  Impl(const PipelineConfig& c, const KittiCalibration& k, cv::Size size, std::unique_ptr<MotionSegmenter> seg)
      : config(c), calib(k), image_size(size), T_cam2_velo(k.T_cam_velo(2)), T_velo_cam2(T_cam2_velo.inverse()),
        lidar(lidarConfigFor(c)), selector(c.keyframes), pending(queuePolicy(c)),
        fusion_schedule(c.fusion_min_distance, c.visibility_min_distance, c.fuse_map) {
    if (config.mode == PipelineMode::kVisualLidar) dynamic.emplace(c.dynamic, k, size);
    if (seg) {
      oracle = seg->name() == "oracle";
      if (seg->name() != "none")
        segmenter = std::make_unique<AsyncSegmenter>(std::move(seg), !waitsForMasks(), c.segmentation_niceness);
    }
    if (config.fuse_map) fusion = std::make_unique<MapFusion>(config.fusion);
    worker = std::make_unique<BackgroundWorker>();
    worker->submit([niceness = config.fusion_niceness] { lowerThreadPriority(niceness); });
    if (config.mode == PipelineMode::kLidar && segmenter && !oracle)
      throw Error("segmenter '" + segmenter->segmenterName() + "' needs images: use --mode visual-lidar");
  }

  static KeyframeQueuePolicy queuePolicy(const PipelineConfig& c) {
    KeyframeQueuePolicy q;
    // Deterministic masks are taken at a fixed lag whatever the segmenter's speed, as kWait's.
    q.wait_for_masks = c.segmentation_policy == SegmentationPolicy::kWait || c.deterministic_masks;
    q.deterministic = c.deterministic_masks;
    q.max_segmentation_lag = c.max_segmentation_lag;
    q.max_mask_wait_ms = c.max_mask_wait_ms;
    q.max_mask_lag = c.max_mask_lag;
    return q;
  }

  SE3 poseOf(size_t frame) const { return graph.pose(frame); }

  /// Hands a refined keyframe to the background worker as the fusion scheduler decides.
  void fuse(const PointCloud& cleaned, const SE3& T_world_velo, size_t frame, const PointCloud& raw,
            bool masked = true) {
    if (!fusion && !scan_sink) return;
    const FusionAction action = fusion_schedule.decide(T_world_velo, masked);
    if (action == FusionAction::kSkip) return;
    const bool fuse_now = action == FusionAction::kFuse;
    auto raw_copy = std::make_shared<PointCloud>(raw);
    auto cleaned_copy = fuse_now ? std::make_shared<PointCloud>(cleaned) : nullptr;
    worker->submit([this, cleaned_copy, raw_copy, T_world_velo, frame] {
      Stopwatch w;
      if (fusion && cleaned_copy) {
        fusion->insert(*cleaned_copy, T_world_velo, raw_copy.get());
        std::lock_guard<std::mutex> lock(background_mutex);
        background.add("fusion", w.elapsedMs());
      } else if (fusion) {
        fusion->addVisibilityScan(*raw_copy, T_world_velo);
        std::lock_guard<std::mutex> lock(background_mutex);
        background.add("visibility_scan", w.elapsedMs());
      }
      if (cleaned_copy && scan_sink) scan_sink(frame, *raw_copy, T_world_velo);
    });
  }

  // ---- lidar mode ----------------------------------------------------------------------
  void processLidar(PipelineFrame& f) {
    FrameReport fr;
    fr.frame = f.index;
    KeyframeReport kr;
    kr.frame = f.index;
    if (oracle) kr.labelled_dynamic = lidar::markMovingFromLabels(f.scan);
    lidar::LidarFrameResult r;
    {
      ScopedStage s(timings, "lidar_odometry");
      r = lidar.process(f.scan);
    }
    for (const auto& [stage, ms] : r.timings_ms) timings.add(stage, ms);
    graph.addFrame(f.index);
    graph.setKeyframePose(f.index, r.pose);
    fr.keyframe = r.keyframe;
    fr.warning = r.warning;
    fr.lidar = r;
    if (r.keyframe) {
      PointCloud cleaned, removed;
      splitByDynamic(f.scan, cleaned, removed);
      append(removed_world, transformCloud(removed, r.pose));
      fuse(cleaned, r.pose, f.index, f.scan);
      kr.lidar = r;
      keyframes.push_back(kr);
    }
    frames.push_back(fr);
  }

  // ---- visual-lidar mode -----------------------------------------------------------------
  void promote(PendingKeyframe& p, const SegmentationResult* seg) {
    KeyframeReport kr;
    kr.frame = p.frame;
    kr.frames_waited = p.waited;
    kr.tracked_before_masks = p.tracked_before_masks;
    kr.masks_late = p.masks_late;
    InstanceMasks masks;
    if (seg) {
      kr.segmentation_ms = seg->elapsed_ms;
      kr.segmentation_skipped = seg->skipped;
      if (!seg->error.empty()) {
        kr.warning = "segmenter failed: " + seg->error + " (keyframe kept unmasked)";
      } else if (!seg->skipped) {
        masks = seg->masks;
        kr.segmented = true;
      }
      std::lock_guard<std::mutex> lock(background_mutex);
      if (!seg->skipped) background.add("segmentation", seg->elapsed_ms);
    }
    kr.instances = masks.scores.size();
    PointCloud& scan = *p.scan;
    DynamicFilterResult filtered;
    {
      ScopedStage s(timings, "dynamic_filter");
      filtered = dynamic->filter(scan, masks);
      markDynamic(scan, filtered);
      if (oracle && config.oracle_full_scan) kr.labelled_dynamic = lidar::markMovingFromLabels(scan);
    }
    kr.dynamic = filtered.counts;
    // The visual estimate seeds the LiDAR scan-to-map refinement.
    const SE3 guess = poseOf(p.frame);
    const std::optional<size_t> before = graph.previousFrame(p.frame);
    const SE3 previous = before ? poseOf(*before) : guess;  // sets the sweep motion (deskew)
    std::vector<SE3> alternatives;
    if (const std::optional<SE3> own = graph.predict(p.frame);
        own && (own->inverse() * guess).translation().norm() > config.hypothesis_disagreement_m)
      alternatives.push_back(*own);
    {
      ScopedStage s(timings, "lidar_mapping");
      kr.lidar = lidar.process(scan, guess, previous, alternatives);
    }
    kr.visual_guess_rejected = kr.lidar.used_alternative;
    const SE3 T_world_velo = kr.lidar.pose;
    if (!kr.lidar.warning.empty() && kr.warning.empty()) kr.warning = kr.lidar.warning;
    // Every frame since the keyframe now hangs off it: the tracker's recent poses move with it,
    // and so do later keyframes that became references before their masks (kAsync).
    tracker->correctWorld(graph.refineKeyframe(p.frame, T_world_velo));
    for (const PendingKeyframe& q : pending)
      if (&q != &p && q.tracker_id) tracker->setKeyframePose(*q.tracker_id, poseOf(q.frame) * T_velo_cam2);
    if (kr.visual_guess_rejected || !trackedOk(p.frame)) {
      // The visual motion is not to be trusted here: restart the motion model from the LiDAR's.
      if (const std::optional<SE3> v = graph.lastVelocity()) {
        const SE3 last = poseOf(graph.latestPosedFrame());
        tracker->setMotion(last * v->inverse() * T_velo_cam2, last * T_velo_cam2);
      }
    }
    {
      ScopedStage s(timings, "keyframe_refresh");
      const SE3 T_world_cam = T_world_velo * T_velo_cam2;
      if (!p.tracker_id) {
        // Masked from the start: it becomes the tracking reference only now.
        const visual::Keyframe& kf = tracker->addKeyframe(p.image, scan, filtered.visual_exclusion, T_world_cam);
        tracker_kf_frame[kf.id] = p.frame;
      } else if (masks.scores.empty()) {
        tracker->setKeyframePose(*p.tracker_id, T_world_cam);
      } else {
        // The first keyframe is tracked against before its masks arrive: refresh its points.
        tracker->refreshKeyframe(*p.tracker_id, p.image, scan, filtered.visual_exclusion, T_world_cam);
      }
    }
    PointCloud cleaned, removed_points;
    splitByDynamic(scan, cleaned, removed_points);
    append(removed_world, transformCloud(removed_points, T_world_velo));
    if (observer) observer(p.frame, p.image, masks, filtered);
    fuse(cleaned, T_world_velo, p.frame, scan, !kr.segmentation_skipped && !kr.masks_late);
    keyframes.push_back(std::move(kr));
  }

  bool trackedOk(size_t frame) const {
    for (auto it = frames.rbegin(); it != frames.rend(); ++it)
      if (it->frame == frame) return it->tracking_ok;
    return true;
  }

  bool segmenterNeedsScans() const { return segmenter && segmenter->needs().neighbour_scans; }

  /// The next keyframe's previous scan. A frame that stayed a frame hands its scan over; a new
  /// keyframe's scan went into `pending` and will be marked dynamic there, so it is copied.
  void keepAsLastScan(size_t frame, PointCloud&& scan) {
    if (!scan.empty()) last_scan = std::make_shared<const PointCloud>(std::move(scan));
    else if (!pending.empty() && pending.back().frame == frame) last_scan = std::make_shared<const PointCloud>(*pending.back().scan);
    else last_scan.reset();
    last_scan_frame = frame;
  }

  /// Whether keyframe p holds frame `f` back for segmentation_lookahead (and did, when true).
  bool holdForLookahead(PendingKeyframe& p, const PipelineFrame& f) {
    if (!segmenterNeedsScans() || static_cast<int>(p.following.size()) + 1 >= config.segmentation_lookahead) return false;
    p.following.push_back({f.image, std::make_shared<const PointCloud>(f.scan)});
    return true;
  }

  /// Sends keyframe p's request. `next_image`, `next_scan`: the frame after the frames p holds
  /// (null at the end of the sequence); with segmentation_lookahead 1 that is frame t+1.
  void submit(PendingKeyframe& p, const cv::Mat& next_image, const PointCloud* next_scan = nullptr) {
    if (!segmenter) return;
    std::vector<PendingKeyframe::Following> after = std::move(p.following);
    if (next_scan) after.push_back({next_image, std::make_shared<const PointCloud>(*next_scan)});
    SegmentationRequest req;
    req.keyframe_id = p.frame;
    req.image_t = p.image;
    req.image_t1 = after.empty() ? next_image : after.front().image;
    req.gt_moving_mask = p.gt_mask;
    req.scan = p.scan;
    req.calib = std::make_shared<KittiCalibration>(calib);
    if (segmenterNeedsScans()) {
      req.previous_scan = p.previous_scan;
      req.T_t_tm1 = p.T_t_tm1;
      req.T_world_t = p.T_world_velo;
      // Frames t+1 .. that are tracked by now have poses; the others follow at constant
      // velocity from the last one known (the frame before t for frame t+1).
      std::optional<SE3> T_t_last = SE3(), step = p.T_t_tm1 ? std::optional<SE3>(p.T_t_tm1->inverse()) : std::nullopt;
      for (size_t k = 0; k < after.size(); ++k) {
        const size_t frame = p.frame + 1 + k;
        std::optional<SE3> T_t_k;
        if (p.T_world_velo && graph.hasPose(frame)) T_t_k = p.T_world_velo->inverse() * graph.pose(frame);
        else if (T_t_last && step) T_t_k = *T_t_last * *step;
        if (T_t_k && T_t_last) step = T_t_last->inverse() * *T_t_k;
        T_t_last = T_t_k;
        if (k == 0) {
          req.next_scan = after[k].scan;
          req.T_t_t1 = T_t_k;
        } else {
          req.later_scans.push_back(after[k].scan);
          if (T_t_k && req.T_t_later.size() + 1 == k) req.T_t_later.push_back(*T_t_k);
        }
      }
      if (req.T_t_later.size() != req.later_scans.size()) req.T_t_later.clear();
    }
    segmenter->submit(std::move(req));
    p.submitted = true;
  }

  /// kWait, and deterministic masks, which are taken at a fixed lag whatever the segmenter's speed.
  bool waitsForMasks() const { return queuePolicy(config).wait_for_masks; }

  /// kAsync: the waiting keyframe becomes the tracking reference now, unmasked, at its tracked pose
  /// (as the first keyframe does); promote() re-selects its points once the masks are there.
  void trackBeforeMasks(PendingKeyframe& p) {
    if (p.tracker_id) return;
    ScopedStage s(timings, "keyframe_before_masks");
    const visual::Keyframe& kf = tracker->addKeyframe(p.image, *p.scan, {}, poseOf(p.frame) * T_velo_cam2);
    tracker_kf_frame[kf.id] = p.frame;
    p.tracker_id = kf.id;
    p.tracked_before_masks = true;
  }

  void tryPromote(MaskNeed need) {
    pending.promote(need, segmenter.get(), timings,
                    [this](PendingKeyframe& p, const SegmentationResult* masks) { promote(p, masks); });
  }

  void processVisual(PipelineFrame& f) {
    if (f.image.empty()) throw Error("frame " + std::to_string(f.index) + ": visual-lidar mode needs image_2");
    FrameReport fr;
    fr.frame = f.index;
    graph.addFrame(f.index);
    if (!tracker) {
      tracker = std::make_unique<visual::DirectTracker>(visual::DirectTracker::forKitti(calib, f.image.size(), config.visual));
      graph.setKeyframePose(f.index, SE3());
      fr.keyframe = true;
      frames.push_back(fr);
      insertKeyframe(f, T_velo_cam2);
      return;
    }
    if (first_scan) bootstrapMotion(f);
    // Segmentation of the pending keyframe (needs this image) runs while this frame is tracked.
    for (PendingKeyframe& p : pending) {
      if (!p.submitted) {
        if (!holdForLookahead(p, f)) submit(p, f.image, &f.scan);
      } else {
        ++p.waited;
      }
    }
    // Frames are tracked against the last masked keyframe while the newest waits for its masks,
    // unless that keyframe was already a poor reference (seen less than a new keyframe needs):
    // then tracking waits for the masks (kAsync: max_mask_wait_ms at most, then the newest
    // keyframe becomes the reference unmasked). Masks waited for in full (one segmentation at
    // most): the first keyframe's, which seeds the LiDAR map and the first frames' tracking, and
    // (kAsync) those of a keyframe tracking failed on, to be refined with its masks before this
    // frame is tracked from a prediction that is probably wrong too (an unmasked or late
    // reference is what fails in stop-and-go traffic).
    const bool poor_reference =
        !frames.empty() && frames.back().visible_ratio < config.keyframes.min_visible_ratio;
    const bool must_wait = !pending.empty() && (keyframes.empty() ||
                                                (!waitsForMasks() && pending.front().tracking_failed));
    if (!pending.empty() && (poor_reference || must_wait)) {
      tryPromote(must_wait ? MaskNeed::kNow : MaskNeed::kNeeded);
      if (!waitsForMasks() && !pending.empty()) trackBeforeMasks(pending.back());
    }
    visual::TrackingResult tr;
    SE3 T_world_cam;
    {
      ScopedStage s(timings, "tracking");
      tr = tracker->track(f.image);
      T_world_cam = tr.T_world_cur;
    }
    if (tr.ok && config.window_refinement && tracker->window().size() > 1) {
      ScopedStage s(timings, "window_refinement");
      const visual::WindowRefinement w = tracker->refineWithWindow(T_world_cam);
      if (w.ok) T_world_cam = w.T_world_cur;
    }
    fr.tracking_ok = tr.ok;
    fr.visible_ratio = tr.stats.visible_ratio;
    fr.inliers = tr.stats.inliers;
    if (!tr.ok) fr.warning = "visual tracking failed (" + tr.failure + "): constant-velocity prediction used";
    const size_t kf_frame = tracker_kf_frame.at(tr.keyframe_id);
    const SE3 T_world_velo = T_world_cam * T_cam2_velo;
    graph.attach(f.index, kf_frame, T_world_velo);
    // One keyframe waits for its masks at a time: frames go on tracking against the last masked
    // keyframe meanwhile (a keyframe is at most max_segmentation_lag frames old when it enters).
    // kAsync: once it is tracked against unmasked, a second keyframe may wait behind it.
    fr.keyframe = pending.mayInsertKeyframe() && selector.decide(tr).insert;
    frames.push_back(fr);
    tryPromote(MaskNeed::kIfReady);
    if (fr.keyframe) {
      insertKeyframe(f, T_world_cam);
      if (!pending.empty() && pending.back().frame == f.index) pending.back().tracking_failed = !tr.ok;
    }
  }

  /// The second frame has no motion prior, and photometric alignment converges only within a
  /// fraction of a metre of the truth while a car moves up to ~3 m per frame (the tracker would
  /// then lock onto "no motion"). The LiDAR registers it to the first scan without a prior (LOAM's
  /// coarse association gates, as lidar mode's second frame) from each forward start, the camera
  /// picks the candidate (motion_bootstrap.hpp), and it seeds the motion model.
  void bootstrapMotion(const PipelineFrame& f) {
    ScopedStage s(timings, "motion_bootstrap");
    std::vector<BootstrapCandidate> candidates = lidarBootstrapCandidates(lidarConfigFor(config), *first_scan, f.scan);
    first_scan.reset();
    for (BootstrapCandidate& c : candidates)
      c.photometric_inlier_ratio = scorePhotometrically(*tracker, f.image, T_velo_cam2, c.T_velo0_velo1);
    const std::optional<BootstrapCandidate> best = pickBootstrapCandidate(std::move(candidates));
    if (!best) return;  // tracking starts from "no motion", as without the bootstrap
    tracker->setMotion(best->T_velo0_velo1.inverse() * T_velo_cam2, T_velo_cam2);  // frame 0 is the world origin
  }

  /// A new keyframe waits in `pending` for its masks; mapping, fusion and its entry into the
  /// tracker follow in promote(). Without a segmenter (and for the first frame, which tracking
  /// needs at once) it enters the tracker now, unmasked, at its tracked pose.
  void insertKeyframe(PipelineFrame& f, const SE3& T_world_cam) {
    ScopedStage s(timings, "keyframe_insert");
    PendingKeyframe p;
    p.frame = f.index;
    p.image = f.image;
    p.gt_mask = f.gt_moving_mask;
    if (segmenterNeedsScans()) p.T_world_velo = T_world_cam * T_cam2_velo;
    if (segmenterNeedsScans() && last_scan && last_scan_frame && graph.hasPose(*last_scan_frame)) {
      p.previous_scan = last_scan;
      p.T_t_tm1 = (T_world_cam * T_cam2_velo).inverse() * graph.pose(*last_scan_frame);
    }
    p.scan = std::make_shared<PointCloud>(std::move(f.scan));
    if (!tracker->hasKeyframe()) first_scan = p.scan;  // for bootstrapMotion, shared (not copied)
    if (!segmenter || !tracker->hasKeyframe()) {
      const visual::Keyframe& kf = tracker->setKeyframe(f.image, *p.scan, {}, T_world_cam);
      tracker_kf_frame[kf.id] = f.index;
      p.tracker_id = kf.id;
    }
    pending.push(std::move(p));
    if (!segmenter) tryPromote(MaskNeed::kNow);
  }
};

Pipeline::Pipeline(const PipelineConfig& config, const KittiCalibration& calib, cv::Size image_size,
                   std::unique_ptr<MotionSegmenter> segmenter)
    : impl_(std::make_unique<Impl>(config, calib, image_size, std::move(segmenter))) {}

Pipeline::~Pipeline() = default;

void Pipeline::process(PipelineFrame frame) {
  if (impl_->finished) throw Error("Pipeline::process after finish()");
  Stopwatch total;
  const size_t index = frame.index;
  if (impl_->config.mode == PipelineMode::kLidar) impl_->processLidar(frame);
  else impl_->processVisual(frame);
  if (impl_->segmenterNeedsScans()) impl_->keepAsLastScan(index, std::move(frame.scan));
  impl_->timings.add("frame_total", total.elapsedMs());
}

void Pipeline::skipFrame(size_t index, const std::string& reason) {
  Impl& s = *impl_;
  s.last_scan.reset();  // the next keyframe has no previous scan
  s.last_scan_frame.reset();
  FrameReport fr;
  fr.frame = index;
  fr.tracking_ok = false;
  fr.warning = reason + ": constant-velocity prediction used";
  s.graph.addFrame(index);
  const std::vector<size_t>& order = s.graph.frameOrder();
  if (s.config.mode == PipelineMode::kLidar) {
    fr.lidar = s.lidar.skipFrame(reason);
    s.graph.setKeyframePose(index, fr.lidar->pose);
  } else if (order.size() == 1) {
    s.graph.setKeyframePose(index, SE3());
  } else {
    // Constant velocity from the last two frames.
    const size_t n = order.size();
    const SE3 a = s.poseOf(order[n - 2]);
    const SE3 b = n >= 3 ? s.poseOf(order[n - 3]) : a;
    const SE3 T_world = a * (b.inverse() * a);
    const size_t kf = s.tracker_kf_frame.empty() ? order.front() : s.tracker_kf_frame.rbegin()->second;
    s.graph.attach(index, kf, T_world);
  }
  s.frames.push_back(fr);
}

void Pipeline::finish() {
  Impl& s = *impl_;
  if (s.finished) return;
  for (PendingKeyframe& p : s.pending)
    if (s.segmenter && !p.submitted) s.submit(p, p.image);
  s.tryPromote(MaskNeed::kNow);
  s.worker->drain();
  s.finished = true;
}

size_t Pipeline::numFrames() const { return impl_->graph.numFrames(); }

std::vector<SE3> Pipeline::posesVelodyne() const { return impl_->graph.poses(); }

std::vector<SE3> Pipeline::posesCam0() const {
  const SE3 Tr = impl_->calib.T_cam0_velo, Tr_inv = Tr.inverse();
  std::vector<SE3> poses;
  for (const SE3& T : posesVelodyne()) poses.push_back(Tr * T * Tr_inv);
  return poses;
}

const StageTimings& Pipeline::timings() const { return impl_->timings; }
const StageTimings& Pipeline::backgroundTimings() const { return impl_->background; }
const std::vector<FrameReport>& Pipeline::frameReports() const { return impl_->frames; }
const std::vector<KeyframeReport>& Pipeline::keyframeReports() const { return impl_->keyframes; }

std::vector<PipelineWarning> Pipeline::warnings() const {
  std::vector<PipelineWarning> w;
  for (const auto& f : impl_->frames)
    if (!f.warning.empty()) w.push_back({f.frame, f.warning});
  for (const auto& k : impl_->keyframes)
    if (!k.warning.empty()) w.push_back({k.frame, "keyframe: " + k.warning});
  std::stable_sort(w.begin(), w.end(), [](const auto& a, const auto& b) { return a.frame < b.frame; });
  return w;
}

const MapFusion* Pipeline::fusion() const { return impl_->finished ? impl_->fusion.get() : nullptr; }
const PointCloud& Pipeline::removedPointsWorld() const { return impl_->removed_world; }

void Pipeline::setKeyframeScanSink(std::function<void(size_t, const PointCloud&, const SE3&)> sink) {
  impl_->scan_sink = std::move(sink);
}
void Pipeline::setKeyframeObserver(KeyframeObserver observer) { impl_->observer = std::move(observer); }

}  // namespace riw::slam
