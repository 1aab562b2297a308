#pragma once
// Reading SegmenterOptions (strings from --segmenter-option KEY=VALUE) for the LibTorch segmenters.
#include <riw/core/error.hpp>
#include <riw/segmentation/motion_segmenter.hpp>

#include <set>
#include <string>

namespace riw::riwnet::detail {

/// The number under `key`, or `fallback` when absent; a non-number throws naming the option.
inline double optionNumber(const SegmenterOptions& o, const std::string& key, double fallback) {
  const auto it = o.find(key);
  if (it == o.end()) return fallback;
  try {
    size_t used = 0;
    const double v = std::stod(it->second, &used);
    if (used == it->second.size()) return v;
  } catch (const std::exception&) {
  }
  throw Error("segmenter option '" + key + "': not a number: '" + it->second + "'");
}

/// Throws riw::Error for the first option not in `known`.
inline void rejectUnknownOptions(const SegmenterOptions& o, const std::set<std::string>& known, const std::string& segmenter) {
  for (const auto& [key, value] : o)
    if (!known.count(key)) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw Error(segmenter + " segmenter: unknown option '" + key + "' (known: " + list + ")");
    }
}

}  // namespace riw::riwnet::detail
