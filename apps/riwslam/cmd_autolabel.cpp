// riwslam autolabel: moving-object labels for a sequence without any, from LiDAR motion alone.
//   riwslam autolabel --sequence DIR/sequences/XX [--poses P.txt] --out DIR [--no-progress]
// Every scan is tested against the scans t +- 1, 2, 3, 5, 8, 12 at the sequence's poses (given,
// or estimated first by the pipeline's LiDAR odometry), then tracked in both time directions
// (frame t takes the clusters that carry on what the tests found in t-3 .. t+3),
// riw/lidar_motion/autolabel.hpp. Writes:
//   DIR/labels/NNNNNN.label        SemanticKITTI format: 252 (moving-car) on moving points, else 0
//   DIR/moving_masks_2/NNNNNN.png  16-bit instance ids of image_2 (the moving clusters projected)
//   DIR/overlay/NNNNNN.png         every 10th frame: image_2 with the masks tinted
//   DIR/image_2, DIR/calib.txt     links to the sequence's, so `riwslam train --data DIR` reads
//                                  DIR as real images with pseudo masks
//   DIR/poses.txt                  the poses used (KITTI, camera 0)
//   DIR/autolabel.json             {frames, moving_points, instances, poses}
// Each frame's files are written atomically once the 3 frames after it are tested; Ctrl-C stops
// after the current frame with autolabel.json.partial (exit 130); a complete run removes a stale .partial.
#include <riw/core/atomic_file.hpp>
#include <riw/core/error.hpp>
#include <riw/core/interrupt.hpp>
#include <riw/core/progress.hpp>
#include <riw/datasets/kitti_io.hpp>
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/lidar_motion/autolabel.hpp>
#include <riw/lidar_motion/lidar_motion_segmenter.hpp>
#include <riw/slam/lidar/lidar_odometry.hpp>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>

#include "commands.hpp"
#include "mask_overlay.hpp"
#include "segment_eval.hpp"  // readVelodynePoses

namespace riw::app {

namespace {

namespace fs = std::filesystem;

struct AutolabelOptions {
  std::string sequence, poses, out;
  bool progress = true;
};

/// T_world_velo of every frame: from --poses (camera 0, KITTI) or the LiDAR odometry.
std::vector<SE3> sequencePoses(const AutolabelOptions& o, const KittiSequence& seq, const InterruptGuard& interrupt) {
  if (!o.poses.empty()) return readVelodynePoses(o.poses, seq);
  std::vector<SE3> poses;
  slam::lidar::LidarOdometry odometry;
  Progress bar("autolabel: poses " + seq.name(), seq.size(), o.progress);
  FrameContent scan_only;
  scan_only.labels = false;
  for (size_t i = 0; i < seq.size(); ++i) {
    if (interrupt.interrupted()) throw Interrupted("autolabel: stopped by a signal while estimating poses (nothing written)");
    poses.push_back(odometry.process(seq.load(i, scan_only).scan).pose);
    bar.tick();
  }
  bar.done();
  return poses;
}

void linkInto(const fs::path& target, const fs::path& link) {
  std::error_code ec;
  fs::remove(link, ec);
  fs::create_symlink(fs::absolute(target), link, ec);
  if (ec) throwFileError(link.string(), 0, "cannot link to " + target.string() + ": " + ec.message());
}

int runAutolabel(const AutolabelOptions& o) {
  const KittiSequence seq = KittiSequence::open(o.sequence, "", false);
  if (!seq.hasVelodyne() || seq.size() == 0)
    throwFileError(seq.directory() + "/velodyne", 0, "no scans (autolabel needs velodyne/NNNNNN.bin)");
  InterruptGuard interrupt;
  const std::vector<SE3> poses = sequencePoses(o, seq, interrupt);
  ensureDirectory(o.out + "/labels");
  const bool images = seq.hasImages();
  if (images) {
    ensureDirectory(o.out + "/moving_masks_2");
    ensureDirectory(o.out + "/overlay");
    linkInto(fs::path(seq.directory()) / "image_2", fs::path(o.out) / "image_2");
  }
  linkInto(fs::path(seq.directory()) / "calib.txt", fs::path(o.out) / "calib.txt");
  const SE3 Tr = seq.calibration().T_cam0_velo;
  std::vector<SE3> cam0;
  for (const SE3& T : poses) cam0.push_back(Tr * T * Tr.inverse());
  kitti::writePoses(o.out + "/poses.txt", cam0);

  const lidar_motion::AutolabelConfig config;
  const lidar_motion::LidarMotionSegmenterConfig mask_config;
  FrameContent scan_only;
  scan_only.labels = false;
  std::map<size_t, PointCloud> window;  // the scans labelFrame(t) reads
  const auto scan = [&](size_t i) -> const PointCloud& { return window.at(i); };
  size_t moving_points = 0, instances = 0, done = 0;
  const auto summary = [&](size_t frames) {
    nlohmann::ordered_json j;
    j["sequence"] = seq.directory();
    j["frames"] = frames;
    j["moving_points"] = moving_points;
    j["instances"] = instances;
    j["poses"] = o.poses.empty() ? "estimated (LiDAR odometry)" : o.poses;
    return j.dump(2) + "\n";
  };
  Progress bar("autolabel " + seq.name(), seq.size(), o.progress);
  lidar_motion::TwoWayTracker tracker(config.motion, config.track_frames);
  const auto write = [&](const lidar_motion::TwoWayTracker::Frame& frame) {
    const size_t t = frame.index;
    std::vector<uint32_t> labels(frame.motion.moving.size(), 0);
    for (size_t i = 0; i < labels.size(); ++i)
      if (frame.motion.moving[i]) labels[i] = 252, ++moving_points;
    kitti::writeLabels(o.out + "/labels/" + kitti::frameName(t) + ".label", labels);
    if (images) {
      const std::string image_path = seq.imagePath(t);
      const cv::Mat image = cv::imread(image_path, cv::IMREAD_COLOR);
      if (image.empty()) throwFileError(image_path, 0, "cannot read the image");
      const InstanceMasks masks = lidar_motion::clusterMasks(frame.scan, frame.motion, seq.calibration(), image.size(), mask_config);
      instances += masks.scores.size();
      const std::string name = kitti::frameName(t) + ".png";
      writeImageAtomic(o.out + "/moving_masks_2/" + name, masks.ids);
      if (t % 10 == 0) writeImageAtomic(o.out + "/overlay/" + name, renderInstanceOverlay(image, masks.ids));
    }
    ++done;
    bar.tick();
  };
  const std::string json_path = o.out + "/autolabel.json";
  for (size_t t = 0; t < seq.size(); ++t) {
    if (interrupt.interrupted()) {
      const std::string text = summary(done);
      writeBytesAtomic(json_path + ".partial", text.data(), text.size());
      throw Interrupted("autolabel: stopped by signal " + std::to_string(interrupt.signal()) + " after " +
                        std::to_string(done) + " of " + std::to_string(seq.size()) + " frames; " + json_path +
                        ".partial says what was written");
    }
    const std::vector<size_t> used = lidar_motion::framesUsedBy(t, seq.size(), config);
    for (auto it = window.begin(); it != window.end();)
      it = it->first < used.front() ? window.erase(it) : std::next(it);
    for (size_t k : used)
      if (!window.count(k)) window.emplace(k, seq.load(k, scan_only).scan);
    lidar_motion::ScanMotion motion = lidar_motion::labelFrame(t, seq.size(), scan, poses, config);
    for (const auto& frame : tracker.push({t, window.at(t), std::move(motion)}, poses[t])) write(frame);
  }
  for (const auto& frame : tracker.finish()) write(frame);
  bar.done();
  const std::string text = summary(done);
  writeBytesAtomic(json_path, text.data(), text.size());
  std::error_code ec;
  fs::remove(json_path + ".partial", ec);
  std::printf("autolabel: %zu frames of %s, %zu moving points, %zu image instances -> %s/{labels,moving_masks_2}\n", done,
              seq.directory().c_str(), moving_points, instances, o.out.c_str());
  return 0;
}

}  // namespace

Command addAutolabelCommand(CLI::App& root) {
  auto opt = std::make_shared<AutolabelOptions>();
  Command c;
  c.cli = root.add_subcommand("autolabel",
                              "Moving-object labels for an unlabelled sequence from LiDAR motion (every scan against "
                              "neighbours in both time directions): SemanticKITTI labels/ and moving_masks_2/");
  c.cli->add_option("--sequence", opt->sequence, "KITTI sequence directory (velodyne/, calib.txt, image_2/)")->required();
  c.cli->add_option("--poses", opt->poses,
                    "KITTI poses (camera 0) of every frame; without, the LiDAR odometry estimates them first");
  c.cli->add_option("--out", opt->out, "Output directory (labels/, moving_masks_2/, overlay/, ...)")->required();
  c.cli->add_flag("!--no-progress", opt->progress, "No progress line");
  c.run = [opt] { return runAutolabel(*opt); };
  return c;
}

}  // namespace riw::app
