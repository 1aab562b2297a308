#pragma once
// Runs a MotionSegmenter on keyframes in a worker thread, as DV-LOAM/RiWNet do, so tracking
// never waits for segmentation. Requests own copies of their inputs; results are collected by
// keyframe id. The segmenter is only ever called from the worker thread.
#include <riw/segmentation/motion_segmenter.hpp>

#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

namespace riw::slam {

struct SegmentationRequest {
  size_t keyframe_id = 0;
  cv::Mat image_t, image_t1;
  cv::Mat gt_moving_mask;                 // for the oracle
  std::shared_ptr<const PointCloud> scan;  // labelled scan of frame t, may be null
  std::shared_ptr<const KittiCalibration> calib;
};

struct SegmentationResult {
  size_t keyframe_id = 0;
  InstanceMasks masks;
  double elapsed_ms = 0;
  std::string error;  // non-empty when the segmenter threw; masks are then empty
};

class AsyncSegmenter {
 public:
  explicit AsyncSegmenter(std::unique_ptr<MotionSegmenter> segmenter);
  ~AsyncSegmenter();  // finishes queued requests, then joins
  AsyncSegmenter(const AsyncSegmenter&) = delete;
  AsyncSegmenter& operator=(const AsyncSegmenter&) = delete;

  void submit(SegmentationRequest request);
  /// The result for keyframe_id if it is ready (and removes it).
  std::optional<SegmentationResult> poll(size_t keyframe_id);
  /// Blocks until the result for keyframe_id is ready (it must have been submitted).
  SegmentationResult wait(size_t keyframe_id);
  size_t pending() const;
  const std::string& segmenterName() const { return name_; }

 private:
  void workerLoop();

  std::unique_ptr<MotionSegmenter> segmenter_;
  std::string name_;
  mutable std::mutex mutex_;
  std::condition_variable work_cv_, done_cv_;
  std::deque<SegmentationRequest> queue_;
  std::map<size_t, SegmentationResult> done_;
  size_t in_flight_ = 0;
  bool stopping_ = false;
  std::thread worker_;
};

}  // namespace riw::slam
