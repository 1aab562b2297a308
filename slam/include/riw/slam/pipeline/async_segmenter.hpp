#pragma once
// Runs a MotionSegmenter on keyframes in a worker thread, as DV-LOAM/RiWNet do, so tracking
// never waits for segmentation. Requests own copies of their inputs; results are collected by
// keyframe id. The segmenter is only ever called from the worker thread. With latest_only, the
// worker takes the newest waiting request and answers the older waiting ones at once as skipped
// (LOAM's mapping drops stale frames the same way): a slow segmenter then always works on the
// freshest keyframe and its queue never grows.
#include <riw/segmentation/motion_segmenter.hpp>

#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>

namespace riw::slam {

struct SegmentationRequest {
  size_t keyframe_id = 0;
  cv::Mat image_t, image_t1;
  cv::Mat gt_moving_mask;                 // for the oracle
  std::shared_ptr<const PointCloud> scan;  // labelled scan of frame t, may be null
  std::shared_ptr<const KittiCalibration> calib;
  // For a segmenter that needs the neighbour scans (own copies; null when absent) and the
  // pipeline's estimates of their poses in frame t (SegmentationContext's T_t_tm1, T_t_t1).
  std::shared_ptr<const PointCloud> previous_scan, next_scan;
  std::optional<SE3> T_t_tm1, T_t_t1;
  std::vector<std::shared_ptr<const PointCloud>> later_scans;  // frames t+2, ... (lookahead)
  std::vector<SE3> T_t_later;
  std::optional<SE3> T_world_t;  // the keyframe's velodyne pose as tracked (SegmentationContext's)
};

struct SegmentationResult {
  size_t keyframe_id = 0;
  InstanceMasks masks;
  double elapsed_ms = 0;
  std::string error;  // non-empty when the segmenter threw; masks are then empty
  bool skipped = false;  // latest_only: a newer request was waiting, this one never ran (no masks)
};

/// Where the keyframe queue takes masks from (AsyncSegmenter; a fake in tests).
class MaskSource {
 public:
  virtual ~MaskSource() = default;
  /// The result for keyframe_id if it is ready (and removes it).
  virtual std::optional<SegmentationResult> poll(size_t keyframe_id) = 0;
  /// Blocks until the result for keyframe_id is ready (it must have been submitted).
  virtual SegmentationResult wait(size_t keyframe_id) = 0;
  /// wait() for at most timeout_ms; nullopt when the result is not ready by then.
  virtual std::optional<SegmentationResult> waitFor(size_t keyframe_id, double timeout_ms) = 0;
  /// The result for keyframe_id is no longer wanted.
  virtual void cancel(size_t keyframe_id) = 0;
};

class AsyncSegmenter : public MaskSource {
 public:
  /// The worker runs `niceness` nice levels below the caller's thread (thread_priority.hpp).
  explicit AsyncSegmenter(std::unique_ptr<MotionSegmenter> segmenter, bool latest_only = false, int niceness = 0);
  ~AsyncSegmenter() override;  // finishes queued requests, then joins
  AsyncSegmenter(const AsyncSegmenter&) = delete;
  AsyncSegmenter& operator=(const AsyncSegmenter&) = delete;

  void submit(SegmentationRequest request);
  std::optional<SegmentationResult> poll(size_t keyframe_id) override;
  SegmentationResult wait(size_t keyframe_id) override;
  std::optional<SegmentationResult> waitFor(size_t keyframe_id, double timeout_ms) override;
  /// The result for keyframe_id is no longer wanted: a queued request is dropped, a running one's
  /// result discarded when it comes, a ready one forgotten.
  void cancel(size_t keyframe_id) override;
  size_t pending() const;
  const std::string& segmenterName() const { return name_; }
  /// What the wrapped segmenter needs besides the images (read once at construction).
  const SegmenterNeeds& needs() const { return needs_; }

 private:
  void workerLoop();

  std::unique_ptr<MotionSegmenter> segmenter_;
  std::string name_;
  SegmenterNeeds needs_;
  bool latest_only_ = false;
  mutable std::mutex mutex_;
  std::condition_variable work_cv_, done_cv_;
  std::deque<SegmentationRequest> queue_;
  std::map<size_t, SegmentationResult> done_;
  std::optional<size_t> running_;  // the request the worker is on
  std::set<size_t> cancelled_;     // running requests whose results are not wanted
  size_t in_flight_ = 0;
  bool stopping_ = false;
  std::thread worker_;
};

}  // namespace riw::slam
