#pragma once
// One worker thread running tasks in submission order (map fusion is not thread-safe, so all
// fusion tasks share one worker). drain() waits for everything queued so far.
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace riw::slam {

class BackgroundWorker {
 public:
  BackgroundWorker();
  ~BackgroundWorker();  // drains, then joins
  BackgroundWorker(const BackgroundWorker&) = delete;
  BackgroundWorker& operator=(const BackgroundWorker&) = delete;

  void submit(std::function<void()> task);
  /// Blocks until the queue is empty and no task runs. Rethrows (as riw::Error) the first
  /// exception a task threw since the last drain.
  void drain();
  size_t queued() const;

 private:
  void loop();
  mutable std::mutex mutex_;
  std::condition_variable work_cv_, idle_cv_;
  std::deque<std::function<void()>> tasks_;
  bool busy_ = false, stopping_ = false;
  std::string first_error_;
  std::thread thread_;
};

}  // namespace riw::slam
