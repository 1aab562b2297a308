#include <riw/core/error.hpp>
#include <riw/core/timing.hpp>
#include <riw/slam/pipeline/async_segmenter.hpp>
#include <riw/slam/pipeline/thread_priority.hpp>

#include <algorithm>
#include <chrono>

namespace riw::slam {

AsyncSegmenter::AsyncSegmenter(std::unique_ptr<MotionSegmenter> segmenter, bool latest_only, int niceness)
    : segmenter_(std::move(segmenter)), name_(segmenter_ ? segmenter_->name() : "none"), latest_only_(latest_only) {
  if (!segmenter_) throw Error("AsyncSegmenter needs a segmenter");
  needs_ = segmenter_->needs();
  worker_ = std::thread([this, niceness] {
    lowerThreadPriority(niceness);
    workerLoop();
  });
}

AsyncSegmenter::~AsyncSegmenter() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  work_cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

void AsyncSegmenter::submit(SegmentationRequest request) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(std::move(request));
    ++in_flight_;
  }
  work_cv_.notify_one();
}

std::optional<SegmentationResult> AsyncSegmenter::poll(size_t id) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = done_.find(id);
  if (it == done_.end()) return std::nullopt;
  SegmentationResult r = std::move(it->second);
  done_.erase(it);
  return r;
}

SegmentationResult AsyncSegmenter::wait(size_t id) {
  std::unique_lock<std::mutex> lock(mutex_);
  done_cv_.wait(lock, [&] { return done_.count(id) > 0; });
  SegmentationResult r = std::move(done_[id]);
  done_.erase(id);
  return r;
}

std::optional<SegmentationResult> AsyncSegmenter::waitFor(size_t id, double timeout_ms) {
  std::unique_lock<std::mutex> lock(mutex_);
  const auto timeout = std::chrono::duration<double, std::milli>(std::max(0.0, timeout_ms));
  if (!done_cv_.wait_for(lock, timeout, [&] { return done_.count(id) > 0; })) return std::nullopt;
  SegmentationResult r = std::move(done_[id]);
  done_.erase(id);
  return r;
}

void AsyncSegmenter::cancel(size_t id) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (done_.erase(id)) return;
  const auto queued = std::find_if(queue_.begin(), queue_.end(), [&](const auto& r) { return r.keyframe_id == id; });
  if (queued != queue_.end()) {
    queue_.erase(queued);
    --in_flight_;
  } else if (running_ == id) {
    cancelled_.insert(id);
  }
}

size_t AsyncSegmenter::pending() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return in_flight_;
}

void AsyncSegmenter::workerLoop() {
  for (;;) {
    SegmentationRequest req;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      work_cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping and drained
      bool skipped_any = false;
      while (latest_only_ && queue_.size() > 1) {
        SegmentationResult skipped;
        skipped.keyframe_id = queue_.front().keyframe_id;
        skipped.skipped = true;
        done_[skipped.keyframe_id] = std::move(skipped);
        queue_.pop_front();
        --in_flight_;
        skipped_any = true;
      }
      if (skipped_any) done_cv_.notify_all();
      req = std::move(queue_.front());
      queue_.pop_front();
      running_ = req.keyframe_id;
    }
    SegmentationResult res;
    res.keyframe_id = req.keyframe_id;
    Stopwatch watch;
    try {
      SegmentationContext ctx;
      ctx.gt_moving_mask = req.gt_moving_mask;
      ctx.scan = req.scan.get();
      ctx.calib = req.calib.get();
      ctx.previous_scan = req.previous_scan.get();
      ctx.next_scan = req.next_scan.get();
      ctx.T_t_tm1 = req.T_t_tm1;
      ctx.T_t_t1 = req.T_t_t1;
      for (const auto& later : req.later_scans) ctx.later_scans.push_back(later.get());
      ctx.T_t_later = req.T_t_later;
      ctx.frame = req.keyframe_id;
      ctx.T_world_t = req.T_world_t;
      res.masks = segmenter_->segment(req.image_t, req.image_t1, ctx);
    } catch (const std::exception& e) {
      res.error = e.what();
    }
    res.elapsed_ms = watch.elapsedMs();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      running_.reset();
      if (cancelled_.erase(res.keyframe_id) == 0) done_[res.keyframe_id] = std::move(res);
      --in_flight_;
    }
    done_cv_.notify_all();
  }
}

}  // namespace riw::slam
