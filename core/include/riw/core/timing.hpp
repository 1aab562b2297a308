#pragma once
// Timers and per-stage timing statistics for run reports and benchmarks.
#include <chrono>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace riw {

class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  void reset() { start_ = std::chrono::steady_clock::now(); }
  double elapsedMs() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
  }
  double elapsedSeconds() const { return elapsedMs() * 1e-3; }

 private:
  std::chrono::steady_clock::time_point start_;
};

struct SampleStats {
  size_t count = 0;
  double mean = 0, median = 0, max = 0, min = 0, total = 0;
};
SampleStats computeStats(std::vector<double> samples);

/// The process's peak resident set size so far (MB; getrusage's ru_maxrss).
double peakRssMb();

/// Collects named per-stage durations (ms); stages keep the order they were first added.
class StageTimings {
 public:
  void add(const std::string& stage, double ms);
  SampleStats stats(const std::string& stage) const;
  const std::vector<std::string>& stages() const { return order_; }
  /// {"stage": {"mean_ms":..,"median_ms":..,"max_ms":..,"count":..}, ...}
  nlohmann::json toJson() const;

 private:
  std::vector<std::string> order_;
  std::map<std::string, std::vector<double>> samples_;
};

/// Adds the scope's duration to a StageTimings on destruction.
class ScopedStage {
 public:
  ScopedStage(StageTimings& timings, std::string stage) : timings_(timings), stage_(std::move(stage)) {}
  ~ScopedStage() { timings_.add(stage_, watch_.elapsedMs()); }
  ScopedStage(const ScopedStage&) = delete;
  ScopedStage& operator=(const ScopedStage&) = delete;

 private:
  StageTimings& timings_;
  std::string stage_;
  Stopwatch watch_;
};

}  // namespace riw
