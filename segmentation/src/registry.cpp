#include <riw/core/error.hpp>
#include <riw/segmentation/motion_segmenter.hpp>
#include <riw/segmentation/oracle_segmenter.hpp>

#include <algorithm>
#include <thread>

namespace riw {

namespace {
/// Reports every pixel static: the "without masks" baseline.
class NoneSegmenter final : public MotionSegmenter {
 public:
  std::string name() const override { return "none"; }
  InstanceMasks segment(const cv::Mat& image_t, const cv::Mat&, const SegmentationContext&) override {
    InstanceMasks m;
    m.ids = cv::Mat::zeros(image_t.rows, image_t.cols, CV_16UC1);
    return m;
  }
};
}  // namespace

SegmenterRegistry SegmenterRegistry::withBuiltins() {
  SegmenterRegistry r;
  r.add("none", [](const SegmenterOptions&) { return std::make_unique<NoneSegmenter>(); });
  r.add("oracle", [](const SegmenterOptions& o) { return std::make_unique<OracleSegmenter>(o); });
  return r;
}

void SegmenterRegistry::add(const std::string& name, SegmenterFactory factory, bool threaded) {
  factories_[name] = Entry{std::move(factory), threaded};
}

std::vector<std::string> SegmenterRegistry::names() const {
  std::vector<std::string> n;
  for (const auto& kv : factories_) n.push_back(kv.first);
  return n;
}

std::unique_ptr<MotionSegmenter> SegmenterRegistry::create(const std::string& name, const SegmenterOptions& options) const {
  const auto it = factories_.find(name);
  if (it == factories_.end()) {
    std::string known;
    for (const auto& n : names()) known += (known.empty() ? "" : ", ") + n;
    throw Error("unknown segmenter '" + name + "' (known: " + known + ")");
  }
  return it->second.factory(options);
}

SegmenterOptions SegmenterRegistry::besidePipelineOptions(const std::string& name, SegmenterOptions options) const {
  const auto it = factories_.find(name);
  if (it != factories_.end() && it->second.threaded && !options.count("threads"))
    options["threads"] = std::to_string(std::max(1u, std::thread::hardware_concurrency() / 2));
  return options;
}

std::unique_ptr<MotionSegmenter> SegmenterRegistry::createBesidePipeline(const std::string& name,
                                                                          SegmenterOptions options) const {
  return create(name, besidePipelineOptions(name, std::move(options)));
}

SegmenterOptions parseSegmenterOptions(const std::vector<std::string>& items) {
  SegmenterOptions o;
  for (const auto& item : items) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0) throw Error("--segmenter-option expects KEY=VALUE, got '" + item + "'");
    o[item.substr(0, eq)] = item.substr(eq + 1);
  }
  return o;
}

std::vector<std::string> segmenterOptionItemsFor(const std::string& segmenter, const std::vector<std::string>& items) {
  std::vector<std::string> out;
  for (const std::string& item : items) {
    const auto colon = item.find(':');
    if (colon != std::string::npos && colon < item.find('=')) {
      if (item.compare(0, colon, segmenter) == 0 && colon == segmenter.size()) out.push_back(item.substr(colon + 1));
    } else {
      out.push_back(item);
    }
  }
  return out;
}

}  // namespace riw
