#include <riw/core/error.hpp>
#include <riw/slam/pipeline/background_worker.hpp>

namespace riw::slam {

BackgroundWorker::BackgroundWorker() : thread_([this] { loop(); }) {}

BackgroundWorker::~BackgroundWorker() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  work_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void BackgroundWorker::submit(std::function<void()> task) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    tasks_.push_back(std::move(task));
  }
  work_cv_.notify_one();
}

void BackgroundWorker::drain() {
  std::unique_lock<std::mutex> lock(mutex_);
  idle_cv_.wait(lock, [&] { return tasks_.empty() && !busy_; });
  if (!first_error_.empty()) {
    const std::string e = first_error_;
    first_error_.clear();
    throw Error(e);
  }
}

size_t BackgroundWorker::queued() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return tasks_.size() + (busy_ ? 1 : 0);
}

void BackgroundWorker::loop() {
  for (;;) {
    std::function<void()> task;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      work_cv_.wait(lock, [&] { return stopping_ || !tasks_.empty(); });
      if (tasks_.empty()) return;
      task = std::move(tasks_.front());
      tasks_.pop_front();
      busy_ = true;
    }
    std::string error;
    try {
      task();
    } catch (const std::exception& e) {
      error = e.what();
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      busy_ = false;
      if (!error.empty() && first_error_.empty()) first_error_ = error;
    }
    idle_cv_.notify_all();
  }
}

}  // namespace riw::slam
