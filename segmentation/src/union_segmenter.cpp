#include <riw/core/error.hpp>
#include <riw/segmentation/union_segmenter.hpp>

#include <opencv2/core.hpp>

#include <iostream>
#include <sstream>

namespace riw {

namespace {

std::vector<std::string> splitList(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) items.push_back(item);
  return items;
}

}  // namespace

InstanceMasks mergeInstances(const std::vector<InstanceMasks>& parts, double merge_overlap, size_t points) {
  InstanceMasks out;
  std::map<uint16_t, int> area;  // merged id -> pixels
  uint16_t next_id = 1;
  for (const InstanceMasks& part : parts) {
    if (points > 0 && part.moving_points.size() == points) {
      if (out.moving_points.empty()) out.moving_points.assign(points, 0);
      for (size_t i = 0; i < points; ++i) out.moving_points[i] |= part.moving_points[i] ? 1 : 0;
    }
    if (part.ids.empty()) continue;
    if (part.ids.type() != CV_16UC1) throw Error("union segmenter: a member's id image is not CV_16UC1");
    if (out.ids.empty()) out.ids = cv::Mat::zeros(part.ids.size(), CV_16UC1);
    if (part.ids.size() != out.ids.size()) throw Error("union segmenter: members' id images differ in size");
    for (const auto& [id, score] : part.scores) {
      const cv::Mat mask = part.ids == id;
      const int size = cv::countNonZero(mask);
      if (size == 0) continue;
      // Overlap with every instance taken so far.
      std::map<uint16_t, int> shared;
      for (int r = 0; r < mask.rows; ++r) {
        const uint8_t* m = mask.ptr<uint8_t>(r);
        const uint16_t* o = out.ids.ptr<uint16_t>(r);
        for (int c = 0; c < mask.cols; ++c)
          if (m[c] && o[c]) ++shared[o[c]];
      }
      uint16_t target = 0;
      double best = 0;
      for (const auto& [other, n] : shared) {
        const double overlap = static_cast<double>(n) / std::min(size, area[other]);
        if (overlap >= merge_overlap && overlap > best) best = overlap, target = other;
      }
      if (target == 0) {
        if (next_id == 0xFFFF) break;  // no id left
        target = next_id++;
        out.scores[target] = score;
      } else {
        out.scores[target] = std::max(out.scores[target], score);
      }
      const cv::Mat free_pixels = mask & (out.ids == 0);
      area[target] += cv::countNonZero(free_pixels);
      out.ids.setTo(cv::Scalar(target), free_pixels);
    }
  }
  // An instance whose pixels were all owned already has none: drop it.
  for (auto it = out.scores.begin(); it != out.scores.end();) {
    if (area[it->first] == 0) it = out.scores.erase(it);
    else ++it;
  }
  return out;
}

UnionSegmenter::UnionSegmenter(std::vector<UnionMember> members, double merge_overlap, WarningSink warn)
    : members_(std::move(members)), merge_overlap_(merge_overlap), warn_(std::move(warn)) {
  if (members_.empty()) throw Error("union segmenter: no members (--segmenter-option members=A,B)");
  for (const UnionMember& m : members_)
    if (!m.segmenter) throw Error("union segmenter: member '" + m.name + "' is null");
  if (!warn_) warn_ = [](const std::string& line) { std::cerr << "warning: " << line << '\n'; };
}

SegmenterNeeds UnionSegmenter::needs() const {
  SegmenterNeeds n;
  for (const UnionMember& m : members_) n.neighbour_scans = n.neighbour_scans || m.segmenter->needs().neighbour_scans;
  return n;
}

InstanceMasks UnionSegmenter::segment(const cv::Mat& image_t, const cv::Mat& image_t1, const SegmentationContext& ctx) {
  std::vector<InstanceMasks> parts;
  for (UnionMember& m : members_) {
    try {
      parts.push_back(m.segmenter->segment(image_t, image_t1, ctx));
    } catch (const std::exception& e) {
      ++failures_[m.name];
      if (last_message_[m.name] != e.what())
        warn_("union segmenter: member '" + m.name + "' failed (its masks are left out): " + e.what());
      last_message_[m.name] = e.what();
    }
  }
  InstanceMasks merged = mergeInstances(parts, merge_overlap_, ctx.scan ? ctx.scan->size() : 0);
  if (merged.ids.empty() && !image_t.empty()) merged.ids = cv::Mat::zeros(image_t.size(), CV_16UC1);
  return merged;
}

void registerUnionSegmenter(SegmenterRegistry& registry) {
  auto members_registry = std::make_shared<const SegmenterRegistry>(registry);
  registry.add(
      "union",
      [members_registry](const SegmenterOptions& options) {
        const auto list = options.find("members");
        if (list == options.end() || splitList(list->second).empty())
          throw Error("union segmenter needs its members: --segmenter-option members=A,B (e.g. riwnet,lidar-motion)");
        double merge_overlap = 0.5;
        if (const auto it = options.find("merge_overlap"); it != options.end()) {
          size_t used = 0;
          try {
            merge_overlap = std::stod(it->second, &used);
          } catch (const std::exception&) {
            used = 0;
          }
          if (used == 0 || used != it->second.size() || !(merge_overlap >= 0 && merge_overlap <= 1))
            throw Error("union segmenter option 'merge_overlap': expected a number in [0, 1], got '" + it->second + "'");
        }
        std::vector<UnionMember> members;
        for (const std::string& name : splitList(list->second)) {
          if (name == "union") throw Error("union segmenter: a union cannot be its own member");
          SegmenterOptions member_options;
          for (const auto& [key, value] : options)
            if (key.find('.') == std::string::npos && key != "members" && key != "merge_overlap")
              member_options[key] = value;
          // Member options given with a prefix win over the shared ones.
          for (const auto& [key, value] : options) {
            const auto dot = key.find('.');
            if (dot != std::string::npos && key.compare(0, dot, name) == 0 && dot == name.size())
              member_options[key.substr(dot + 1)] = value;
          }
          members.push_back({name, members_registry->create(name, member_options)});
        }
        return std::make_unique<UnionSegmenter>(std::move(members), merge_overlap);
      },
      true);  // threaded: createBesidePipeline's threads option reaches the LibTorch members
}

}  // namespace riw
