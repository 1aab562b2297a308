#pragma once
// A segmenter the test holds up: every call after the first `free_calls` blocks until the test
// opens the gate (or 10 s pass, so a pipeline that waits for it shows up as slow instead of
// hanging), then marks pixel (0, 0) as instance 1. Counts the calls that started.
#include <riw/segmentation/motion_segmenter.hpp>

#include <chrono>
#include <condition_variable>
#include <mutex>

namespace riw::slam {

class GatedSegmenter final : public MotionSegmenter {
 public:
  struct Gate {
    std::mutex mutex;
    std::condition_variable cv;
    bool open = false;
    int started = 0;
    int free_calls = 0;  // calls that pass before the gate

    void release() {
      {
        std::lock_guard<std::mutex> lock(mutex);
        open = true;
      }
      cv.notify_all();
    }
    /// Until n calls have started (at most 10 s).
    void waitStarted(int n) {
      std::unique_lock<std::mutex> lock(mutex);
      cv.wait_for(lock, std::chrono::seconds(10), [&] { return started >= n; });
    }
    int startedCount() {
      std::lock_guard<std::mutex> lock(mutex);
      return started;
    }
    bool isOpen() {
      std::lock_guard<std::mutex> lock(mutex);
      return open;
    }
  };

  explicit GatedSegmenter(Gate* gate) : gate_(gate) {}
  std::string name() const override { return "gated"; }
  InstanceMasks segment(const cv::Mat& image_t, const cv::Mat&, const SegmentationContext&) override {
    std::unique_lock<std::mutex> lock(gate_->mutex);
    ++gate_->started;
    gate_->cv.notify_all();
    if (gate_->started > gate_->free_calls)
      gate_->cv.wait_for(lock, std::chrono::seconds(10), [&] { return gate_->open; });
    InstanceMasks m;
    m.ids = cv::Mat::zeros(image_t.size(), CV_16UC1);
    m.ids.at<uint16_t>(0, 0) = 1;
    m.scores[1] = 1.f;
    return m;
  }

 private:
  Gate* gate_;
};

}  // namespace riw::slam
