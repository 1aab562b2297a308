#include "segment_eval.hpp"

#include "mask_overlay.hpp"

#include <riw/core/atomic_file.hpp>
#include <riw/core/error.hpp>
#include <riw/core/progress.hpp>
#include <riw/datasets/kitti_io.hpp>
#include <riw/datasets/segmentation_dataset.hpp>
#include <riw/slam/map/map_exporter.hpp>  // kittiVelodyneWorldPose

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <tuple>

namespace riw::app {

ScoringInput subsetScoringInput(const std::string& root, const std::vector<std::string>& subsets,
                                const std::string& split) {
  struct Source {
    size_t dataset, sample;
    std::vector<size_t> groups;
  };
  auto datasets = std::make_shared<std::vector<SegmentationDataset>>();
  std::map<std::pair<std::string, std::string>, size_t> index_of;  // (image_t, image_t1) -> source
  std::vector<Source> sources;
  for (size_t g = 0; g < subsets.size(); ++g) {
    SegmentationDatasetOptions options;
    options.subset = subsets[g];
    options.split = split;
    datasets->push_back(SegmentationDataset::open(root, options));
    const SegmentationDataset& d = datasets->back();
    for (size_t i = 0; i < d.size(); ++i) {
      const auto key = std::make_pair(d.sample(i).image_t, d.sample(i).image_t1);
      auto [it, fresh] = index_of.emplace(key, sources.size());
      if (fresh) sources.push_back({datasets->size() - 1, i, {}});
      std::vector<size_t>& groups = sources[it->second].groups;
      if (std::find(groups.begin(), groups.end(), g) == groups.end()) groups.push_back(g);
    }
  }
  // Consecutive frames of one scene and variant next to each other: a segmenter can reuse t+1.
  std::stable_sort(sources.begin(), sources.end(), [&](const Source& a, const Source& b) {
    const SegmentationSample& x = (*datasets)[a.dataset].sample(a.sample);
    const SegmentationSample& y = (*datasets)[b.dataset].sample(b.sample);
    return std::tie(x.scene, x.variant, x.frame) < std::tie(y.scene, y.variant, y.frame);
  });
  ScoringInput input;
  input.groups = subsets;
  auto where = std::make_shared<std::vector<std::pair<size_t, size_t>>>();
  for (const Source& s : sources) {
    input.pair_groups.push_back(s.groups);
    where->emplace_back(s.dataset, s.sample);
  }
  input.load = [datasets, where](size_t i) {
    const auto [dataset, sample] = where->at(i);
    SegmentationPair p = (*datasets)[dataset].load(sample);
    return LabelledPair{std::move(p.image_t), std::move(p.image_t1), std::move(p.mask_t)};
  };
  return input;
}

SequencePairReader::SequencePairReader(const KittiSequence& sequence, std::string variant)
    : sequence_(sequence), variant_(std::move(variant)) {
  if (!sequence_.hasImages(variant_))
    throwFileError(sequence_.directory() + "/" + variant_, 0, "no images (expected " + variant_ + "/000000.png)");
}

cv::Mat SequencePairReader::image(size_t i) {
  const auto it = cache_.find(i);
  if (it != cache_.end()) return it->second;
  const std::string path = sequence_.imagePath(i, variant_);
  cv::Mat m = cv::imread(path, cv::IMREAD_COLOR);
  if (m.empty()) throwFileError(path, 0, "cannot read the image");
  while (cache_.size() >= 2) cache_.erase(cache_.begin());  // frames go forward: drop the oldest
  cache_.emplace(i, m);
  return m;
}

std::pair<cv::Mat, cv::Mat> SequencePairReader::pair(size_t t) {
  cv::Mat image_t = image(t);
  cv::Mat image_t1 = image(pairedFrame(t, sequence_.size()));
  if (image_t1.size() != image_t.size())
    throwFileError(sequence_.imagePath(pairedFrame(t, sequence_.size()), variant_), 0,
                   "size differs from " + sequence_.imagePath(t, variant_));
  return {image_t, image_t1};
}

std::vector<uint8_t> predictedMovingPoints(const cv::Mat& ids, const std::vector<uint8_t>& flags,
                                           const PointCloud& scan, const KittiCalibration& calib) {
  if (!flags.empty()) return flags;
  std::vector<uint8_t> moving(scan.size(), 0);
  for (size_t i = 0; i < scan.size(); ++i) {
    if (!scan.xyz[i].allFinite()) continue;
    const auto uv = calib.projectVelodyne(2, scan.xyz[i].cast<double>());
    if (!uv) continue;
    const int u = static_cast<int>(std::lround((*uv)(0))), v = static_cast<int>(std::lround((*uv)(1)));
    if (u >= 0 && v >= 0 && u < ids.cols && v < ids.rows && ids.at<uint16_t>(v, u) > 0) moving[i] = 1;
  }
  return moving;
}

std::vector<SE3> readVelodynePoses(const std::string& path, const KittiSequence& sequence) {
  const std::vector<SE3> cam0 = kitti::readPoses(path);
  if (cam0.size() != sequence.size())
    throwFileError(path, 0, std::to_string(cam0.size()) + " poses for the " + std::to_string(sequence.size()) +
                                " frames of " + sequence.directory());
  std::vector<SE3> velo;
  for (const SE3& T : cam0) velo.push_back(slam::kittiVelodyneWorldPose(T, sequence.calibration().T_cam0_velo));
  return velo;
}

KittiScores scoreOnKittiLabels(MotionSegmenter& segmenter, const KittiSequence& sequence, bool progress,
                               const PointMetricConfig& config, const std::vector<SE3>& poses_velo,
                               const std::string& overlay_dir) {
  if (!sequence.hasLabels())
    throwFileError(sequence.directory() + "/labels", 0, "no SemanticKITTI labels (--kitti needs labels/NNNNNN.label)");
  if (!poses_velo.empty() && poses_velo.size() != sequence.size())
    throw Error(std::to_string(poses_velo.size()) + " poses for the " + std::to_string(sequence.size()) + " frames of " +
                sequence.directory());
  SequencePairReader reader(sequence, "image_2");
  if (!overlay_dir.empty()) ensureDirectory(overlay_dir);
  const bool neighbours = segmenter.needs().neighbour_scans;
  FrameContent what;  // scan + labels
  std::map<size_t, Frame> frames;  // the frames t-1, t, t+1 read so far
  const auto frame = [&](size_t i) -> const Frame& {
    auto it = frames.find(i);
    if (it == frames.end()) it = frames.emplace(i, sequence.load(i, what)).first;
    return it->second;
  };
  KittiScores total;
  Progress bar("segment-eval " + sequence.name(), sequence.size(), progress);
  for (size_t t = 0; t < sequence.size(); ++t) {
    while (!frames.empty() && frames.begin()->first + 1 < t) frames.erase(frames.begin());
    const auto [image_t, image_t1] = reader.pair(t);
    const Frame& current = frame(t);
    SegmentationContext ctx;
    ctx.scan = &current.scan;
    ctx.calib = &sequence.calibration();
    ctx.frame = t;
    if (!poses_velo.empty()) ctx.T_world_t = poses_velo[t];
    if (neighbours) {
      if (t > 0) ctx.previous_scan = &frame(t - 1).scan;
      if (t + 1 < sequence.size()) ctx.next_scan = &frame(t + 1).scan;
      if (!poses_velo.empty()) {
        if (t > 0) ctx.T_t_tm1 = poses_velo[t].inverse() * poses_velo[t - 1];
        if (t + 1 < sequence.size()) ctx.T_t_t1 = poses_velo[t].inverse() * poses_velo[t + 1];
      }
    }
    const InstanceMasks masks = segmenter.segment(image_t, image_t1, ctx);
    const cv::Mat ids = masks.ids.empty() ? cv::Mat::zeros(image_t.size(), CV_16UC1) : masks.ids;
    if (ids.type() != CV_16UC1 || ids.size() != image_t.size())
      throw Error(segmenter.name() + " segmenter: returned an id image of the wrong size or type for " +
                  sequence.imagePath(t));
    if (!masks.moving_points.empty() && masks.moving_points.size() != current.scan.size())
      throw Error(segmenter.name() + " segmenter: flagged " + std::to_string(masks.moving_points.size()) +
                  " points of the " + std::to_string(current.scan.size()) + " of " + sequence.velodynePath(t));
    const std::vector<ProjectedLabel> labelled = projectLabels(current.scan, sequence.calibration(), image_t.size());
    total.image += countPointMetrics(ids, labelled, config);
    if (!overlay_dir.empty())
      writeImageAtomic(overlay_dir + "/" + kitti::frameName(t) + ".png", renderLabelledPointOverlay(image_t, ids, labelled));
    total.flagged_frames += masks.moving_points.empty() ? 0 : 1;
    total.points += countMovingPoints(current.scan.label,
                                      predictedMovingPoints(ids, masks.moving_points, current.scan, sequence.calibration()));
    bar.tick();
  }
  bar.done();
  return total;
}

}  // namespace riw::app
