#pragma once
// The segmentation plugin interface: given the keyframe image and the next image, return the
// moving-object instance masks of the keyframe. No LibTorch in this header; RiWNet and the
// TorchScript segmenter register themselves from riw::riwnet.
#include <riw/core/camera.hpp>
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace riw {

/// What a segmenter may use besides the images (the oracle reads ground truth from here).
struct SegmentationContext {
  cv::Mat gt_moving_mask;        // CV_16UC1 dataset mask of frame t, may be empty
  const PointCloud* scan = nullptr;  // frame t scan with labels, may be null
  const KittiCalibration* calib = nullptr;  // to project labelled scan points into image_2
  // The neighbour scans, given to a segmenter whose needs() ask for them (velodyne frames), and
  // the caller's estimates of their poses in frame t's velodyne frame (p_t = T_t_t1 * p_t1);
  // a pose is absent when the caller has none (the segmenter then estimates it).
  const PointCloud* previous_scan = nullptr;  // frame t-1, may be null
  const PointCloud* next_scan = nullptr;      // frame t+1, may be null
  std::optional<SE3> T_t_tm1, T_t_t1;
  // Frames t+2, t+3, ... when the caller looks further ahead (the pipeline's
  // segmentation_lookahead), with its pose predictions in frame t (T_t_later[k] for
  // later_scans[k]; empty: none).
  std::vector<const PointCloud*> later_scans;
  std::vector<SE3> T_t_later;
  // Frame t's index in its sequence and the caller's estimate of its velodyne pose in a world
  // frame that successive calls share (p_world = T_world_t * p_t), for a segmenter that keeps
  // earlier keyframes (lidar-motion's far neighbours); absent when the caller has none.
  std::optional<size_t> frame;
  std::optional<SE3> T_world_t;
};

/// Inputs beyond the images that a segmenter wants; callers skip the cost of the others.
struct SegmenterNeeds {
  bool neighbour_scans = false;  // SegmentationContext::previous_scan / next_scan and their poses
};

class MotionSegmenter {
 public:
  virtual ~MotionSegmenter() = default;
  virtual std::string name() const = 0;
  virtual SegmenterNeeds needs() const { return {}; }
  /// Instance masks of image_t (uint16 ids, 0 = static) with a score per instance, and
  /// optionally per-point moving flags of ctx.scan (InstanceMasks::moving_points).
  virtual InstanceMasks segment(const cv::Mat& image_t, const cv::Mat& image_t1, const SegmentationContext& ctx) = 0;
};

/// Options passed to a segmenter factory (model path, thresholds, device...).
using SegmenterOptions = std::map<std::string, std::string>;
using SegmenterFactory = std::function<std::unique_ptr<MotionSegmenter>(const SegmenterOptions&)>;

/// --segmenter-option items "KEY=VALUE" -> options (a later key wins). Throws riw::Error
/// quoting an item without '=' or with an empty key.
SegmenterOptions parseSegmenterOptions(const std::vector<std::string>& items);
/// The items for one segmenter of several (compare): "NAME:KEY=VALUE" goes to NAME only (as
/// KEY=VALUE), "KEY=VALUE" to every segmenter.
std::vector<std::string> segmenterOptionItemsFor(const std::string& segmenter, const std::vector<std::string>& items);

/// Name -> factory. An explicit object (no global state): apps build one and let each plugin
/// library add its segmenters with its own register function.
class SegmenterRegistry {
 public:
  /// A registry with the built-in segmenters ("none", "oracle").
  static SegmenterRegistry withBuiltins();
  /// `threaded`: the segmenter runs its own intra-op threads and takes a `threads` option
  /// (LibTorch ones), so createBesidePipeline shares the cores with the pipeline.
  void add(const std::string& name, SegmenterFactory factory, bool threaded = false);
  bool has(const std::string& name) const { return factories_.count(name) > 0; }
  std::vector<std::string> names() const;
  /// Throws riw::Error "unknown segmenter 'x' (known: ...)".
  std::unique_ptr<MotionSegmenter> create(const std::string& name, const SegmenterOptions& options = {}) const;
  /// As create, for a segmenter that runs beside the pipeline (run, compare, benchmarks): a
  /// threaded segmenter gets threads = half the cores (at least 1) unless `options` set
  /// threads, so its intra-op threads and the pipeline's (tracking + LiDAR mapping, fusion) do
  /// not oversubscribe the machine: with 2 LibTorch threads beside the pipeline on 2 cores,
  /// OpenMP's spin-waiting made RiWNet 7x slower (4.4 s instead of 0.63 s a keyframe pair).
  std::unique_ptr<MotionSegmenter> createBesidePipeline(const std::string& name, SegmenterOptions options) const;
  /// The options createBesidePipeline passes to the factory.
  SegmenterOptions besidePipelineOptions(const std::string& name, SegmenterOptions options) const;

 private:
  struct Entry {
    SegmenterFactory factory;
    bool threaded = false;
  };
  std::map<std::string, Entry> factories_;
};

}  // namespace riw
