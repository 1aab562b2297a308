#include <riw/segmentation/oracle_segmenter.hpp>
#include <riw/slam/pipeline/async_segmenter.hpp>

#include <gtest/gtest.h>

#include "gated_segmenter.hpp"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <thread>

namespace riw::slam {
namespace {

/// Marks a square whose corner is the keyframe id; sleeps to make the work visibly async.
class SlowSquareSegmenter final : public MotionSegmenter {
 public:
  explicit SlowSquareSegmenter(std::atomic<int>* calls) : calls_(calls) {}
  std::string name() const override { return "square"; }
  InstanceMasks segment(const cv::Mat& a, const cv::Mat&, const SegmentationContext&) override {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    ++*calls_;
    InstanceMasks m;
    m.ids = cv::Mat::zeros(a.size(), CV_16UC1);
    const int k = a.at<uint8_t>(0, 0);
    m.ids(cv::Rect(k, k, 4, 4)).setTo(static_cast<uint16_t>(k + 1));
    m.scores[static_cast<uint16_t>(k + 1)] = 1.f;
    return m;
  }
  std::atomic<int>* calls_;
};

SegmentationRequest requestFor(size_t id) {
  SegmentationRequest r;
  r.keyframe_id = id;
  r.image_t = cv::Mat::zeros(4, 4, CV_8UC3);
  return r;
}

class ThrowingSegmenter final : public MotionSegmenter {
 public:
  std::string name() const override { return "throws"; }
  InstanceMasks segment(const cv::Mat&, const cv::Mat&, const SegmentationContext&) override {
    throw std::runtime_error("model exploded");
  }
};

TEST(AsyncSegmenter, ResultsArriveByKeyframeIdWithoutBlockingSubmit) {
  std::atomic<int> calls{0};
  AsyncSegmenter seg(std::make_unique<SlowSquareSegmenter>(&calls));
  for (size_t k = 0; k < 5; ++k) {
    SegmentationRequest r;
    r.keyframe_id = k;
    r.image_t = cv::Mat(20, 20, CV_8UC1, cv::Scalar(static_cast<int>(k)));
    seg.submit(std::move(r));
  }
  // submit() only queues: five 20 ms requests cannot all have run when it returns.
  EXPECT_LT(calls.load(), 5);
  for (size_t k : {3u, 0u, 4u, 1u, 2u}) {
    const SegmentationResult r = seg.wait(k);
    EXPECT_EQ(r.keyframe_id, k);
    EXPECT_TRUE(r.error.empty());
    EXPECT_EQ(r.masks.ids.at<uint16_t>(static_cast<int>(k) + 1, static_cast<int>(k) + 1), k + 1);
    EXPECT_EQ(r.masks.ids.at<uint16_t>(19, 19), 0);
  }
  EXPECT_EQ(calls.load(), 5);
  EXPECT_EQ(seg.pending(), 0u);
  EXPECT_FALSE(seg.poll(2).has_value());  // already taken
}

/// Records the nice value of the thread it runs on, and of a thread that thread starts (as a
/// LibTorch segmenter's OpenMP team is started from its first call).
class NiceRecordingSegmenter final : public MotionSegmenter {
 public:
  std::string name() const override { return "nice"; }
  InstanceMasks segment(const cv::Mat&, const cv::Mat&, const SegmentationContext&) override {
    own = threadNice();
    std::thread([this] { child = threadNice(); }).join();
    return {};
  }
  static int threadNice() { return getpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid))); }
  int own = -100, child = -100;
};

TEST(AsyncSegmenter, ItsWorkerAndTheThreadsItStartsRunNicenessLevelsBelowTheCaller) {
  const int base = NiceRecordingSegmenter::threadNice();
  if (base + 3 > 19) GTEST_SKIP() << "already at nice " << base;
  auto recorder = std::make_unique<NiceRecordingSegmenter>();
  NiceRecordingSegmenter* r = recorder.get();
  {
    AsyncSegmenter seg(std::move(recorder), false, 3);
    seg.submit(requestFor(1));
    seg.wait(1);
    EXPECT_EQ(r->own, base + 3);
    EXPECT_EQ(r->child, base + 3);
  }
  EXPECT_EQ(NiceRecordingSegmenter::threadNice(), base);  // the caller's thread is untouched
  auto plain = std::make_unique<NiceRecordingSegmenter>();
  NiceRecordingSegmenter* p = plain.get();
  AsyncSegmenter seg(std::move(plain));
  seg.submit(requestFor(2));
  seg.wait(2);
  EXPECT_EQ(p->own, base);
}

TEST(AsyncSegmenter, ErrorsAreReportedNotThrownAcrossThreads) {
  AsyncSegmenter seg(std::make_unique<ThrowingSegmenter>());
  SegmentationRequest r;
  r.keyframe_id = 7;
  r.image_t = cv::Mat::zeros(4, 4, CV_8UC3);
  seg.submit(r);
  const SegmentationResult res = seg.wait(7);
  EXPECT_NE(res.error.find("model exploded"), std::string::npos);
  EXPECT_TRUE(res.masks.ids.empty());
}

TEST(AsyncSegmenter, LatestOnlySegmentsTheNewestWaitingRequestAndSkipsTheOlderOnes) {
  GatedSegmenter::Gate gate;
  AsyncSegmenter seg(std::make_unique<GatedSegmenter>(&gate), /*latest_only=*/true);
  seg.submit(requestFor(0));
  gate.waitStarted(1);  // 0 runs (blocked in the gate) while 1, 2, 3 queue up
  for (size_t k : {1u, 2u, 3u}) seg.submit(requestFor(k));
  EXPECT_FALSE(seg.waitFor(0, 20).has_value());  // still running: the wait is bounded
  EXPECT_EQ(seg.pending(), 4u);
  gate.release();
  const SegmentationResult r0 = seg.wait(0), r1 = seg.wait(1), r2 = seg.wait(2), r3 = seg.wait(3);
  EXPECT_FALSE(r0.skipped);
  EXPECT_EQ(r0.masks.scores.size(), 1u);
  for (const SegmentationResult* r : {&r1, &r2}) {
    EXPECT_TRUE(r->skipped) << r->keyframe_id;
    EXPECT_TRUE(r->masks.ids.empty());
    EXPECT_TRUE(r->error.empty());
  }
  EXPECT_FALSE(r3.skipped);
  EXPECT_EQ(r3.masks.scores.size(), 1u);
  EXPECT_EQ(gate.startedCount(), 2);  // the segmenter ran on 0 and 3 only
  EXPECT_EQ(seg.pending(), 0u);
}

TEST(AsyncSegmenter, WithoutLatestOnlyEveryRequestIsSegmentedInOrder) {
  GatedSegmenter::Gate gate;
  AsyncSegmenter seg(std::make_unique<GatedSegmenter>(&gate));
  for (size_t k : {0u, 1u, 2u}) seg.submit(requestFor(k));
  gate.release();
  for (size_t k : {0u, 1u, 2u}) EXPECT_FALSE(seg.wait(k).skipped);
  EXPECT_EQ(gate.startedCount(), 3);
}

TEST(AsyncSegmenter, OracleUsesTheDatasetMask) {
  AsyncSegmenter seg(std::make_unique<OracleSegmenter>());
  SegmentationRequest r;
  r.keyframe_id = 1;
  r.image_t = cv::Mat::zeros(10, 10, CV_8UC3);
  r.gt_moving_mask = cv::Mat::zeros(10, 10, CV_16UC1);
  r.gt_moving_mask.at<uint16_t>(2, 3) = 9;
  seg.submit(r);
  const auto res = seg.wait(1);
  EXPECT_EQ(res.masks.ids.at<uint16_t>(2, 3), 9);
  EXPECT_EQ(res.masks.scores.count(9), 1u);
  EXPECT_EQ(cv::countNonZero(res.masks.ids), 1);
}

}  // namespace
}  // namespace riw::slam
