// riwslam compare: the DV-LOAM pipeline once per segmenter on one sequence, one table.
//
//   riwslam compare --sequence DIR/sequences/XX [--gt POSES] [--segmenters none,oracle,...]
//                   [--out DIR] [--mode visual-lidar|lidar] [--config FILE] [--frames A:B]
//                   [--image-variant image_2] [--segmenter-option [NAME:]KEY=VALUE ...]
//                   [--lengths 100,200,...] [--rpe-delta 100] [--no-progress]
//
// Per segmenter: trajectory metrics of `riwslam eval` (KITTI t_err / r_err, RPE, ATE; against
// --gt, default DIR/poses/XX.txt; skipped with a note without ground truth), map scores of
// `riwslam map-eval` (SA / DA / AA; only with labels/) and timing (wall ms per frame and mean ms
// per call of each pipeline stage).
//
// Map scores: the pipeline's maps live in the world frame of the first processed velodyne frame
// and are built with the ESTIMATED poses. The ground truth is therefore the labelled scans of the
// keyframes fused into the map (named by maps/pcd/NNNNNN.pcd) transformed with the same run's estimated
// velodyne poses, so SA / DA measure the cleaning, not the drift. Both map_cleaned.pcd (after
// the OctoMap step) and map_accumulated.pcd (before it: mask + cluster removal only) are scored,
// and map_cleaned.pcd once more against only the ground-truth points inside camera 2's image
// (the image segmenter's view: the LiDAR sees 360 degrees, the camera about 90).
//
// Output layout (every file written atomically):
//   OUT/<segmenter>/poses.txt               KITTI poses (T_world_cam0), one per processed frame
//   OUT/<segmenter>/poses.report.json       the run report of `riwslam run`
//   OUT/<segmenter>/poses.txt.partial       only when a bad frame or SIGINT/SIGTERM stopped that
//                                           run (compare then stops, exit 130 for a signal)
//   OUT/<segmenter>/maps/...                map_exporter.hpp layout (map_cleaned.pcd, ...)
//   OUT/<segmenter>/overlays/mask_NNNNNN.png mask overlays of the first few keyframes with masks
//   OUT/compare.json                        see compareJson() below
//   OUT/compare.txt                         the table (also printed to stdout)
//   OUT/plots/trajectories.png              top view of all estimates (+ ground truth)
//   OUT/plots/translation_error.png         t_err vs segment length (only with ground truth)
//   OUT/plots/rotation_error.png            r_err vs segment length (only with ground truth)
#include <riw/core/atomic_file.hpp>
#include <riw/core/error.hpp>
#include <riw/core/frame_range.hpp>
#include <riw/core/log.hpp>
#include <riw/datasets/kitti_io.hpp>
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/slam/map/map_exporter.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <optional>
#include <set>

#include "commands.hpp"
#include "compare_maps.hpp"
#include "compare_report.hpp"
#include "eval_report.hpp"
#include "pipeline_runner.hpp"
#include "segmenters.hpp"

namespace riw::app {
namespace {

/// Segmenter names become directory names: each must be known, unique and path-safe.
void checkSegmenters(const std::vector<std::string>& names) {
  if (names.empty()) throw Error("--segmenters: no segmenter given");
  const SegmenterRegistry registry = makeSegmenterRegistry();
  std::set<std::string> seen;
  for (const std::string& n : names) {
    if (!registry.has(n)) {
      std::string known;
      for (const std::string& k : registry.names()) known += (known.empty() ? "" : ", ") + k;
      throw Error("--segmenters: unknown segmenter '" + n + "' (known: " + known + ")");
    }
    if (!seen.insert(n).second) throw Error("--segmenters: '" + n + "' is listed twice");
  }
}

void checkOptions(const std::vector<std::string>& segmenters, const std::vector<std::string>& items) {
  for (const std::string& s : segmenters) parseSegmenterOptions(segmenterOptionItemsFor(s, items));
  for (const std::string& item : items) {
    const auto colon = item.find(':');
    if (colon != std::string::npos && colon < item.find('=') &&
        std::find(segmenters.begin(), segmenters.end(), item.substr(0, colon)) == segmenters.end())
      throw Error("--segmenter-option '" + item + "': '" + item.substr(0, colon) + "' is not in --segmenters");
  }
}

void copyFileAtomic(const std::string& from, const std::string& to) {
  std::ifstream in(from, std::ios::binary);
  if (!in) throwFileError(from, 0, "cannot read");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  writeBytesAtomic(to, bytes.data(), bytes.size());
}

SegmenterRun runOne(const CompareOptions& o, const KittiSequence& seq, const std::string& name) {
  SegmenterRun r;
  r.name = name;
  r.dir = o.out + "/" + name;
  ensureDirectory(r.dir);
  PipelineRunOptions p;
  p.sequence = o.sequence;
  p.mode = o.mode;
  p.segmenter = name;
  p.segmenter_options = segmenterOptionItemsFor(name, o.segmenter_options);
  p.config = o.config;
  p.frames = o.frames;
  p.image_variant = o.image_variant;
  p.map_out = r.dir + "/maps";
  p.partial_path = r.dir + "/poses.txt.partial";
  p.overlay_dir = o.overlays > 0 ? r.dir + "/overlays" : "";
  p.max_overlays = o.overlays;
  p.skip_bad_frames = o.skip_bad_frames;
  p.progress = o.progress;
  r.run = runPipeline(p);
  kitti::writePoses(r.dir + "/poses.txt", r.run.poses_cam0);
  std::error_code ec;  // a .partial left by an earlier compare that stopped is out of date now
  std::filesystem::remove(p.partial_path, ec);
  writeFileAtomic(r.dir + "/poses.report.json", [&](std::ostream& s) { s << r.run.report.dump(2) << "\n"; });
  if (seq.hasLabels()) {
    r.fused_frames = fusedFrames(p.map_out, r.run);
    const FusedScans fused = loadFusedScans(seq, r.run, r.fused_frames);
    const KittiCalibration& calib = seq.calibration();
    const std::string cleaned = slam::MapLayout::cleanedPcd(p.map_out);
    r.cleaned = scoreMapFile(cleaned, fused, calib, o);
    r.accumulated = scoreMapFile(slam::MapLayout::accumulatedPcd(p.map_out), fused, calib, o);
    if (o.mode == "visual-lidar") r.cleaned_view = scoreMapFile(cleaned, fused, calib, o, seq.imageSize());
    r.cleaned_raw_rule = scoreMapFile(cleaned, fused, calib, o, {}, MapRule::kRawPoints);
    r.full = scoreMapFile(slam::MapLayout::cleanedFullPcd(p.map_out), fused, calib, o, {}, MapRule::kRawPoints);
  }
  spdlog::info("compare: {}: {} frames, {:.1f} ms/frame", name, r.run.poses_cam0.size(), r.run.mean_frame_ms);
  return r;
}

int runCompare(const CompareOptions& o) {
  checkSegmenters(o.segmenters);
  checkOptions(o.segmenters, o.segmenter_options);
  const KittiSequence seq = KittiSequence::open(o.sequence, o.gt);
  const auto [begin, end] = parseFrameRange(o.frames, seq.size());
  if (seq.groundTruth().empty())
    spdlog::warn("compare: {} has no ground truth (poses/{}.txt; see --gt): trajectory metrics are skipped",
                 seq.directory(), seq.name());
  ensureDirectory(o.out);

  std::vector<SegmenterRun> runs;
  for (const std::string& name : o.segmenters) runs.push_back(runOne(o, seq, name));

  // Trajectory metrics on the processed range of the ground truth.
  std::optional<EvalReportInput> eval;
  if (!seq.groundTruth().empty()) {
    eval.emplace();
    eval->gt_file = seq.groundTruthPath();
    eval->config.rpe_delta_m = o.rpe_delta_m;
    eval->config.kitti.lengths_m = o.lengths_m;
    for (const auto& r : runs) {
      const size_t n = r.run.poses_cam0.size();
      if (eval->gt.empty()) {
        // Re-expressed so the first processed frame's camera is the world, as the estimates.
        const SE3 origin_inv = seq.groundTruth()[begin].inverse();
        for (size_t i = begin; i < begin + n; ++i) eval->gt.push_back(origin_inv * seq.groundTruth()[i]);
      }
      if (n != eval->gt.size()) throw Error("compare: " + r.name + " returned " + std::to_string(n) + " poses for " +
                                            std::to_string(eval->gt.size()) + " frames");
      EvaluatedEstimate e;
      e.name = r.name;
      e.file = r.dir + "/poses.txt";
      e.poses = r.run.poses_cam0;
      e.metrics = slam::evaluateTrajectory(eval->gt, e.poses, eval->config);
      eval->estimates.push_back(std::move(e));
    }
    if (eval->estimates.front().metrics.kitti.num_segments == 0)
      spdlog::warn("compare: the ground truth is {:.1f} m long, shorter than the shortest segment length: t_err and "
                   "r_err are n/a (see --lengths)",
                   eval->estimates.front().metrics.gt_length_m);
  }
  (void)end;

  const std::string plots = o.out + "/plots";
  ensureDirectory(plots);
  if (eval)
    writeEvalPlots(plots, *eval);
  else
    writeTrajectoryPlot(plots + "/trajectories.png", runs);
  for (const auto& r : runs) {
    const std::string top = slam::MapLayout::topView(r.dir + "/maps");
    if (std::filesystem::is_regular_file(top)) copyFileAtomic(top, plots + "/map_topview_" + r.name + ".png");
  }

  const EvalReportInput* ev = eval ? &*eval : nullptr;
  const std::string table = formatCompareTable(o, seq, runs, ev);
  writeFileAtomic(o.out + "/compare.txt", [&](std::ostream& s) { s << table; });
  const nlohmann::ordered_json j = compareJson(o, seq, runs, ev);
  writeFileAtomic(o.out + "/compare.json", [&](std::ostream& s) { s << j.dump(2) << "\n"; });
  std::cout << table;
  std::cout.flush();
  spdlog::info("compare: wrote {}/compare.txt, compare.json and plots/", o.out);
  return 0;
}

}  // namespace

Command addCompareCommand(CLI::App& root) {
  auto o = std::make_shared<CompareOptions>();
  Command c;
  c.cli = root.add_subcommand("compare",
                              "Run the pipeline once per segmenter and compare trajectory metrics, map cleaning "
                              "(SA/DA/AA) and timing in one table, JSON and plots");
  c.cli->add_option("--sequence", o->sequence, "sequence directory (.../sequences/XX)")->required();
  c.cli->add_option("--gt", o->gt, "ground-truth poses (KITTI format; default: the sequence's poses/XX.txt)");
  c.cli->add_option("--segmenters", o->segmenters, "comma-separated segmenters to compare (none, oracle, torchscript, ...)")
      ->delimiter(',')
      ->capture_default_str();
  c.cli->add_option("--out", o->out, "output directory (per segmenter: poses, report, maps, overlays; compare.*, plots/)")
      ->capture_default_str();
  c.cli->add_option("--mode", o->mode, "visual-lidar (DV-LOAM pipeline) | lidar")
      ->check(CLI::IsMember({"lidar", "visual-lidar"}))
      ->capture_default_str();
  c.cli->add_option("--config", o->config, "YAML pipeline config (as riwslam run)");
  c.cli->add_option("--frames", o->frames, "frame range A:B (frames A..B-1; A: or :B open-ended)");
  c.cli->add_option("--image-variant", o->image_variant, "image folder to track on (e.g. image_2_fog)")
      ->capture_default_str();
  c.cli->add_option("--segmenter-option", o->segmenter_options, "KEY=VALUE for every segmenter, or NAME:KEY=VALUE for segmenter NAME only (e.g. torchscript:model=net.pt)");
  c.cli->add_option("--lengths", o->lengths_m,
                    "segment lengths of the KITTI metric, metres, comma separated (shorter ones suit short sequences)")
      ->delimiter(',')
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  c.cli->add_option("--rpe-delta", o->rpe_delta_m, "path distance of the distance-based RPE, metres")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  c.cli->add_option("--map-tolerance", o->map_tolerance, "SA/DA: a ground-truth point is kept when a map point is this close (m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  c.cli->add_option("--map-max-range", o->map_max_range, "SA/DA: ground-truth points farther from the sensor are dropped (m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  c.cli->add_option("--overlays", o->overlays, "mask overlays written per segmenter (keyframes with masks)")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  c.cli->add_flag("--skip-bad-frames", o->skip_bad_frames, "predict unreadable frames and go on instead of stopping");
  c.cli->add_flag("!--no-progress", o->progress, "no progress line");
  c.run = [o] { return runCompare(*o); };
  return c;
}

}  // namespace riw::app
