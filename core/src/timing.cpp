#include <riw/core/timing.hpp>

#include <sys/resource.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <numeric>

namespace riw {

SampleStats computeStats(std::vector<double> s) {
  SampleStats st;
  st.count = s.size();
  if (s.empty()) return st;
  std::sort(s.begin(), s.end());
  st.total = std::accumulate(s.begin(), s.end(), 0.0);
  st.mean = st.total / s.size();
  st.min = s.front();
  st.max = s.back();
  const size_t n = s.size();
  st.median = n % 2 ? s[n / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
  return st;
}

void StageTimings::add(const std::string& stage, double ms) {
  auto it = samples_.find(stage);
  if (it == samples_.end()) {
    order_.push_back(stage);
    it = samples_.emplace(stage, std::vector<double>{}).first;
  }
  it->second.push_back(ms);
}

SampleStats StageTimings::stats(const std::string& stage) const {
  const auto it = samples_.find(stage);
  return it == samples_.end() ? SampleStats{} : computeStats(it->second);
}

nlohmann::json StageTimings::toJson() const {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& name : order_) {
    const SampleStats s = stats(name);
    j[name] = {{"mean_ms", s.mean}, {"median_ms", s.median}, {"max_ms", s.max}, {"count", s.count}};
  }
  return j;
}

double peakRssMb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // kilobytes on Linux
}

}  // namespace riw
