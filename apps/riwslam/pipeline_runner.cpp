#include "pipeline_runner.hpp"

#include <riw/core/frame_range.hpp>

#include <riw/core/atomic_file.hpp>
#include <riw/core/error.hpp>
#include <riw/core/interrupt.hpp>
#include <riw/core/progress.hpp>
#include <riw/core/timing.hpp>
#include <riw/datasets/kitti_io.hpp>
#include <riw/slam/map/map_exporter.hpp>

#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include <future>
#include <optional>

#include "commands.hpp"  // Interrupted
#include "segmenters.hpp"

namespace riw::app {

slam::PipelineConfig loadPipelineConfig(const std::string& path, const std::string& mode) {
  slam::PipelineConfig config;
  if (!path.empty()) {
    ConfigReader reader = ConfigReader::fromFile(path);
    config = slam::PipelineConfig::fromConfig(reader);
    reader.finish();
  }
  if (!mode.empty()) config.mode = slam::parsePipelineMode(mode);
  return config;
}

cv::Mat renderMaskOverlay(const cv::Mat& image, const InstanceMasks& masks) {
  cv::Mat out = image.channels() == 3 ? image.clone() : cv::Mat();
  if (out.empty()) cv::cvtColor(image, out, cv::COLOR_GRAY2BGR);
  if (masks.ids.empty()) return out;
  for (int y = 0; y < out.rows; ++y) {
    const uint16_t* id = masks.ids.ptr<uint16_t>(y);
    cv::Vec3b* px = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < out.cols; ++x) {
      if (!id[x]) continue;
      // A distinct tint per instance id (golden-angle hues).
      cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar((id[x] * 47) % 180, 220, 255)), bgr;
      cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
      const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
      for (int k = 0; k < 3; ++k) px[x][k] = static_cast<uint8_t>(0.45 * px[x][k] + 0.55 * c[k]);
    }
  }
  cv::Mat edges;
  cv::Canny(masks.binary(), edges, 50, 150);
  out.setTo(cv::Scalar(255, 255, 255), edges);
  return out;
}

namespace {
nlohmann::json statsJson(std::vector<double> samples) {
  const SampleStats s = computeStats(std::move(samples));
  return {{"mean", s.mean}, {"median", s.median}, {"max", s.max}, {"min", s.min}};
}

/// Lidar mode: features, matches and iterations per frame, converged / skipped frames and the
/// labelled moving points the oracle dropped.
nlohmann::json lidarSummary(const slam::Pipeline& p) {
  std::vector<double> edges, planes, iterations, matches;
  size_t converged = 0, skipped = 0, dynamic = 0;
  for (const auto& f : p.frameReports()) {
    if (!f.lidar) continue;
    const auto& r = *f.lidar;
    if (!r.skipped) {
      edges.push_back(static_cast<double>(r.edges));
      planes.push_back(static_cast<double>(r.planes));
      iterations.push_back(r.iterations);
      matches.push_back(r.edge_matches + r.plane_matches);
    }
    converged += r.converged, skipped += r.skipped, dynamic += r.dynamic_points;
  }
  return {{"edges_per_frame", statsJson(edges)},   {"planes_per_frame", statsJson(planes)},
          {"matches_per_frame", statsJson(matches)}, {"iterations", statsJson(iterations)},
          {"converged_frames", converged},           {"skipped_frames", skipped},
          {"dynamic_points_dropped", dynamic}};
}

nlohmann::json buildReport(const PipelineRunOptions& o, const slam::Pipeline& p, const KittiSequence& seq,
                           size_t first, double wall_s, const StageTimings& load) {
  nlohmann::json keyframes = nlohmann::json::array();
  size_t mask_removed = 0, cluster_removed = 0, flag_removed = 0, labelled = 0;
  for (const auto& k : p.keyframeReports()) {
    mask_removed += k.dynamic.mask_removed;
    cluster_removed += k.dynamic.cluster_removed;
    flag_removed += k.dynamic.flag_removed;
    labelled += k.labelled_dynamic;
    keyframes.push_back({{"frame", first + k.frame},
                         {"instances", k.instances},
                         {"segmentation_ms", k.segmentation_ms},
                         {"frames_waited", k.frames_waited},
                         {"segmented", k.segmented},
                         {"tracked_before_masks", k.tracked_before_masks},
                         {"segmentation_skipped", k.segmentation_skipped},
                         {"masks_late", k.masks_late},
                         {"mask_removed", k.dynamic.mask_removed},
                         {"cluster_removed", k.dynamic.cluster_removed},
                         {"flag_removed", k.dynamic.flag_removed},
                         {"labelled_dynamic", k.labelled_dynamic},
                         {"edges", k.lidar.edges},
                         {"planes", k.lidar.planes},
                         {"iterations", k.lidar.iterations},
                         {"converged", k.lidar.converged}});
  }
  nlohmann::json per_frame = nlohmann::json::array();
  size_t tracking_failures = 0;
  for (const auto& f : p.frameReports()) {
    tracking_failures += f.tracking_ok ? 0 : 1;
    nlohmann::json j = {{"frame", first + f.frame}, {"keyframe", f.keyframe}};
    if (f.lidar) {
      const auto& r = *f.lidar;
      double total_ms = 0;
      for (const auto& [stage, ms] : r.timings_ms)
        if (stage == "total") total_ms = ms;
      j.update({{"edges", r.edges}, {"planes", r.planes}, {"matches", r.edge_matches + r.plane_matches},
                {"iterations", r.iterations}, {"converged", r.converged}, {"skipped", r.skipped}, {"total_ms", total_ms}});
    } else {
      j.update({{"tracking_ok", f.tracking_ok}, {"visible_ratio", f.visible_ratio}, {"inliers", f.inliers}});
    }
    per_frame.push_back(std::move(j));
  }
  nlohmann::json warnings = nlohmann::json::array();
  for (const auto& w : p.warnings()) warnings.push_back({{"frame", first + w.frame}, {"message", w.message}});
  nlohmann::json timing = p.timings().toJson();
  timing.update(load.toJson());  // adds "load"
  const double n = static_cast<double>(p.numFrames());
  nlohmann::json report = {{"sequence", seq.directory()},
          {"mode", o.mode},
          {"segmenter", o.segmenter},
          {"config", o.config},
          {"image_variant", o.image_variant},
          {"first_frame", first},
          {"frames", p.numFrames()},
          {"keyframes", p.keyframeReports().size()},
          {"wall_time_s", wall_s},
          {"frames_per_second", wall_s > 0 ? n / wall_s : 0.0},
          {"mean_frame_ms", n > 0 ? 1000.0 * wall_s / n : 0.0},
          {"timing_ms", timing},
          {"background_timing_ms", p.backgroundTimings().toJson()},
          {"dynamic_points",
           {{"mask_removed", mask_removed}, {"cluster_removed", cluster_removed}, {"flag_removed", flag_removed},
            {"labelled", labelled}}},
          {"tracking_failures", tracking_failures},
          {"warnings", warnings},
          {"per_keyframe", keyframes},
          {"per_frame", per_frame}};
  if (!p.frameReports().empty() && p.frameReports().front().lidar) report.update(lidarSummary(p));
  return report;
}
}  // namespace

PipelineRunOutput runPipeline(const PipelineRunOptions& o) {
  const KittiSequence seq = KittiSequence::open(o.sequence);
  slam::PipelineConfig config = loadPipelineConfig(o.config, o.mode);
  if (o.map_out.empty()) config.fuse_map = false;  // nobody reads the map: no fusion work
  const bool visual = config.mode == slam::PipelineMode::kVisualLidar;
  const SegmenterRegistry registry = makeSegmenterRegistry();
  std::unique_ptr<MotionSegmenter> segmenter =
      registry.createBesidePipeline(o.segmenter, parseSegmenterOptions(o.segmenter_options));
  const bool oracle = o.segmenter == "oracle";
  if (visual && !seq.hasImages(o.image_variant))
    throw Error(seq.directory() + ": --mode visual-lidar needs " + o.image_variant + "/*.png");
  if (oracle && !seq.hasLabels() && !(visual && seq.hasMovingMasks()))
    throw Error(seq.directory() + ": --segmenter oracle needs labels/ or moving_masks_2/");
  const auto [begin, end] = parseFrameRange(o.frames, seq.size());

  FrameContent content;
  content.labels = seq.hasLabels();
  content.image = visual;
  content.image_variant = o.image_variant;
  content.moving_mask = visual && oracle && seq.hasMovingMasks();
  const cv::Size image_size = visual ? seq.imageSize() : cv::Size();
  slam::Pipeline pipeline(config, seq.calibration(), image_size, std::move(segmenter));

  std::unique_ptr<slam::MapExporter> exporter;
  if (!o.map_out.empty()) {
    slam::MapExportConfig export_config;
    export_config.view.up_axis = "z";  // the pipeline's world is the first velodyne frame
    exporter = std::make_unique<slam::MapExporter>(o.map_out, export_config);
    const slam::MapExporter* ex = exporter.get();
    pipeline.setKeyframeScanSink([ex, begin = begin](size_t frame, const PointCloud& scan, const SE3& pose) {
      ex->writeKeyframeScan(begin + frame, scan, pose);
    });
  }
  int overlays = 0;
  if (!o.overlay_dir.empty()) {
    ensureDirectory(o.overlay_dir);
    pipeline.setKeyframeObserver([&, begin = begin](size_t frame, const cv::Mat& image, const InstanceMasks& masks,
                                                    const slam::DynamicFilterResult&) {
      if (overlays >= o.max_overlays || masks.scores.empty()) return;
      ++overlays;
      writeImageAtomic(o.overlay_dir + "/mask_" + kitti::frameName(begin + frame) + ".png", renderMaskOverlay(image, masks));
    });
  }

  // Frames are read one ahead in a loader thread, so decoding overlaps processing.
  struct Loaded {
    Frame frame;
    double ms = 0;
  };
  auto loadFrame = [&seq, &content](size_t i) {
    Stopwatch lw;
    Loaded l;
    l.frame = seq.load(i, content);
    l.ms = lw.elapsedMs();
    return l;
  };
  StageTimings load;
  Stopwatch wall;
  Progress progress("run " + seq.name() + " [" + o.segmenter + "]", end - begin, o.progress);
  // Stops the run with the poses so far in partial_path (bad frame, Ctrl-C, kill).
  auto stopWithPartial = [&](const std::string& why, bool interrupted) {
    progress.done();
    pipeline.finish();
    if (!o.partial_path.empty()) kitti::writePoses(o.partial_path, pipeline.posesCam0());
    const std::string msg = why + (o.partial_path.empty() ? "" : " (poses so far kept in " + o.partial_path + ")");
    if (interrupted) throw Interrupted(msg);
    throw Error(msg);
  };
  InterruptGuard interrupt;
  std::future<Loaded> next = std::async(std::launch::async, loadFrame, begin);
  for (size_t i = begin; i < end; ++i) {
    if (interrupt.interrupted())
      stopWithPartial(seq.directory() + ": stopped by signal " + std::to_string(interrupt.signal()) + " before frame " +
                          std::to_string(i),
                      true);
    std::future<Loaded> current = std::move(next);
    if (i + 1 < end) next = std::async(std::launch::async, loadFrame, i + 1);
    Loaded loaded;
    try {
      Stopwatch waited;
      loaded = current.get();
      load.add("load", loaded.ms);
      load.add("load_wait", waited.elapsedMs());
    } catch (const Error& e) {
      if (!o.skip_bad_frames) stopWithPartial(e.what(), false);
      spdlog::warn("frame {}: {} (predicted)", i, e.what());
      pipeline.skipFrame(i - begin, std::string("bad frame: ") + e.what());
      progress.tick();
      continue;
    }
    slam::PipelineFrame f;
    f.index = i - begin;
    f.scan = std::move(loaded.frame.scan);
    f.image = std::move(loaded.frame.image);
    f.gt_moving_mask = std::move(loaded.frame.moving_mask);
    pipeline.process(std::move(f));
    progress.tick();
  }
  pipeline.finish();
  progress.done();
  PipelineRunOutput out;
  out.wall_s = wall.elapsedSeconds();
  out.first_frame = begin;
  out.poses_cam0 = pipeline.posesCam0();
  out.poses_velo = pipeline.posesVelodyne();
  out.mean_frame_ms = out.poses_cam0.empty() ? 0 : 1000.0 * out.wall_s / out.poses_cam0.size();
  std::optional<slam::MapExportSummary> maps;
  if (exporter && pipeline.fusion()) {
    maps = exporter->writeMaps(*pipeline.fusion(), pipeline.removedPointsWorld());
    spdlog::info("maps in {}: {} cleaned points, {} removed", o.map_out, maps->cleaned_points, maps->removed_points);
  }
  out.report = buildReport(o, pipeline, seq, begin, out.wall_s, load);
  if (maps)
    out.report["maps"] = {{"fused_scans", pipeline.fusion()->numScans()},
                          {"cleaned_points", maps->cleaned_points},
                          {"cleaned_full_points", maps->cleaned_full_points},
                          {"accumulated_points", maps->accumulated_points},
                          {"removed_points", maps->removed_points}};
  // Peak memory of the whole process so far (the map grows with the fused scans; per-frame
  // records are a few hundred bytes each).
  out.report["peak_rss_mb"] = peakRssMb();
  return out;
}

}  // namespace riw::app
