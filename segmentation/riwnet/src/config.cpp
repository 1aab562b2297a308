#include <riw/core/error.hpp>
#include <riw/riwnet/config.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace riw::riwnet {

namespace {

/// Shortest decimal text that reads back to exactly `v`.
std::string exact(double v) {
  char buf[40];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

template <typename T>
std::string list(const std::vector<T>& values) {
  std::ostringstream s;
  s << "[";
  for (size_t i = 0; i < values.size(); ++i) s << (i ? ", " : "") << values[i];
  s << "]";
  return s.str();
}

void readBackbone(ConfigReader r, BackboneConfig& b) {
  r.get("depth", b.depth).get("width", b.width, 0.05, 4.0).get("frozen_bn", b.frozen_bn);
  if (b.depth != 18 && b.depth != 34 && b.depth != 50 && b.depth != 101)
    r.failKey("depth", "'backbone.depth' = " + std::to_string(b.depth) + " is not one of: 18, 34, 50, 101");
}

void readNeck(ConfigReader r, NeckConfig& n) {
  r.getChoice("type", n.type, neckNames());
  r.get("channels", n.channels, int64_t{16}, int64_t{1024});
  r.get("pti", n.pti).get("arm", n.arm).get("bpa", n.bpa);
  r.get("pti_patch", n.pti_patch, int64_t{1}, int64_t{7});
  if (n.pti_patch % 2 == 0) r.failKey("pti_patch", "'neck.pti_patch' must be odd");
  r.get("pti_embed_channels", n.pti_embed_channels, int64_t{1}, int64_t{1024});
  r.get("pti_key_stride_c5", n.pti_key_stride_c5, int64_t{1}, int64_t{8});
  r.get("pti_key_stride_c4", n.pti_key_stride_c4, int64_t{1}, int64_t{8});
}

void readTemporal(ConfigReader r, TemporalConfig& t) {
  r.get("enabled", t.enabled).get("levels", t.levels).get("kernel", t.kernel, int64_t{1}, int64_t{7});
  for (int level : t.levels)
    if (level < 2 || level > 6) r.failKey("levels", "'temporal.levels' holds " + std::to_string(level) + ": levels are 2..6");
  if (t.kernel % 2 == 0) r.failKey("kernel", "'temporal.kernel' must be odd");
}

void readHead(ConfigReader r, RiWNetConfig& c, bool& ranges_given) {
  r.getChoice("size", c.head_size, {"light", "full"});
  applyHeadSize(c.head_size, c.head);
  HeadConfig& h = c.head;
  r.get("num_classes", h.num_classes, int64_t{1}, int64_t{1000});
  r.get("channels", h.channels, int64_t{32}, int64_t{2048});
  r.get("stacked_convs", h.stacked_convs, int64_t{1}, int64_t{8});
  r.get("kernel_channels", h.kernel_channels, int64_t{32}, int64_t{1024});
  r.get("mask_channels", h.mask_mid_channels, int64_t{32}, int64_t{1024});
  r.get("grids", h.grids).get("strides", h.strides).get("sigma", h.sigma, 0.01, 1.0);
  std::vector<std::vector<double>> ranges;
  r.get("scale_ranges", ranges);
  ranges_given = !ranges.empty();
  if (ranges_given) {
    h.scale_ranges.clear();
    for (const auto& pair : ranges) {
      if (pair.size() != 2 || !(pair[0] >= 0 && pair[1] > pair[0]))
        r.failKey("scale_ranges", "'head.scale_ranges' must be pairs [lo, hi] with 0 <= lo < hi");
      h.scale_ranges.emplace_back(pair[0], pair[1]);
    }
  }
}

void readInference(ConfigReader r, InferenceConfig& i) {
  r.get("score_threshold", i.score_threshold, 0.0, 1.0).get("mask_threshold", i.mask_threshold, 0.0, 1.0);
  r.get("update_threshold", i.update_threshold, 0.0, 1.0).get("nms_sigma", i.nms_sigma, 0.0, 100.0);
  r.get("nms_pre", i.nms_pre, int64_t{1}, int64_t{100000}).get("max_instances", i.max_instances, int64_t{1}, int64_t{10000});
}

}  // namespace

std::vector<std::pair<double, double>> scaledScaleRanges(double input_short_side) {
  const double s = input_short_side / 448.0;
  return {{1 * s, 56 * s}, {28 * s, 112 * s}, {56 * s, 224 * s}, {112 * s, 448 * s}, {224 * s, 896 * s}};
}

void applyHeadSize(const std::string& size, HeadConfig& head) {
  if (size == "light") {
    head.stacked_convs = 2, head.channels = 256, head.kernel_channels = 128, head.mask_mid_channels = 128;
  } else if (size == "full") {
    head.stacked_convs = 4, head.channels = 512, head.kernel_channels = 256, head.mask_mid_channels = 128;
  } else {
    throw Error("unknown head size '" + size + "' (known: light, full)");
  }
}

RiWNetConfig::RiWNetConfig() {
  applyHeadSize(head_size, head);
  head.in_channels = neck.channels;
  head.scale_ranges = scaledScaleRanges(static_cast<double>(std::min(input.height, input.width)));
}

RiWNetConfig RiWNetConfig::fromYaml(ConfigReader& reader) {
  RiWNetConfig c;
  ConfigReader input = reader.section("input");
  input.get("height", c.input.height, int64_t{32}, int64_t{4096}).get("width", c.input.width, int64_t{32}, int64_t{8192});
  input.get("pad_multiple", c.input.pad_multiple, int64_t{32}, int64_t{256});
  if (c.input.pad_multiple % 32 != 0) input.failKey("pad_multiple", "'input.pad_multiple' must be a multiple of 32");
  readBackbone(reader.section("backbone"), c.backbone);
  readNeck(reader.section("neck"), c.neck);
  readTemporal(reader.section("temporal"), c.temporal);
  bool ranges_given = false;
  readHead(reader.section("head"), c, ranges_given);
  if (!ranges_given) c.head.scale_ranges = scaledScaleRanges(static_cast<double>(std::min(c.input.height, c.input.width)));
  c.head.in_channels = c.neck.channels;
  readInference(reader.section("inference"), c.inference);
  ConfigReader loss = reader.section("loss");
  loss.get("focal_gamma", c.loss.focal_gamma, 0.0, 10.0).get("focal_alpha", c.loss.focal_alpha, 0.0, 1.0);
  loss.get("dice_weight", c.loss.dice_weight, 0.0, 100.0);
  reader.finish();
  c.validate();
  return c;
}

namespace {
/// fromYaml with every error naming `source` (validation errors carry no file of their own).
RiWNetConfig readNamed(ConfigReader reader, const std::string& source) {
  try {
    return RiWNetConfig::fromYaml(reader);
  } catch (const Error& e) {
    const std::string msg = e.what();
    if (msg.rfind(source, 0) == 0) throw;
    throwFileError(source, 0, msg);
  }
}
}  // namespace

RiWNetConfig RiWNetConfig::fromFile(const std::string& path) { return readNamed(ConfigReader::fromFile(path), path); }

RiWNetConfig RiWNetConfig::fromString(const std::string& yaml, const std::string& source) {
  return readNamed(ConfigReader::fromString(yaml, source), source);
}

void RiWNetConfig::validate() const {
  const size_t levels = head.grids.size();
  if (levels != 5) throw Error("head.grids must have 5 entries (P2..P6), got " + std::to_string(levels));
  if (head.strides.size() != levels || head.scale_ranges.size() != levels)
    throw Error("head.grids, head.strides and head.scale_ranges must have the same length");
  for (int64_t g : head.grids)
    if (g < 1) throw Error("head.grids must be positive");
  if (head.channels % 32 || head.kernel_channels % 32 || head.mask_mid_channels % 32)
    throw Error("head channels must be multiples of 32 (GroupNorm 32)");
  if (neck.arm && neck.type == "riwfpn" && neck.channels % 16)
    throw Error("neck.channels must be a multiple of 16 for FcaNet's 16 frequency groups");
}

std::string RiWNetConfig::toYaml() const {
  std::ostringstream y;
  y << "input: {height: " << input.height << ", width: " << input.width << ", pad_multiple: " << input.pad_multiple << "}\n";
  y << "backbone: {depth: " << backbone.depth << ", width: " << exact(backbone.width)
    << ", frozen_bn: " << (backbone.frozen_bn ? "true" : "false") << "}\n";
  y << "neck: {type: " << neck.type << ", channels: " << neck.channels << ", pti: " << (neck.pti ? "true" : "false")
    << ", arm: " << (neck.arm ? "true" : "false") << ", bpa: " << (neck.bpa ? "true" : "false")
    << ", pti_patch: " << neck.pti_patch << ", pti_embed_channels: " << neck.pti_embed_channels
    << ", pti_key_stride_c5: " << neck.pti_key_stride_c5 << ", pti_key_stride_c4: " << neck.pti_key_stride_c4 << "}\n";
  y << "temporal: {enabled: " << (temporal.enabled ? "true" : "false") << ", levels: " << list(temporal.levels)
    << ", kernel: " << temporal.kernel << "}\n";
  y << "head:\n  size: " << head_size << "\n  num_classes: " << head.num_classes << "\n  channels: " << head.channels
    << "\n  stacked_convs: " << head.stacked_convs << "\n  kernel_channels: " << head.kernel_channels
    << "\n  mask_channels: " << head.mask_mid_channels << "\n  grids: " << list(head.grids)
    << "\n  strides: " << list(head.strides) << "\n  sigma: " << exact(head.sigma) << "\n  scale_ranges: [";
  for (size_t i = 0; i < head.scale_ranges.size(); ++i)
    y << (i ? ", " : "") << "[" << exact(head.scale_ranges[i].first) << ", " << exact(head.scale_ranges[i].second) << "]";
  y << "]\n";
  y << "inference: {score_threshold: " << exact(inference.score_threshold) << ", mask_threshold: " << exact(inference.mask_threshold)
    << ", update_threshold: " << exact(inference.update_threshold) << ", nms_sigma: " << exact(inference.nms_sigma)
    << ", nms_pre: " << inference.nms_pre << ", max_instances: " << inference.max_instances << "}\n";
  y << "loss: {focal_gamma: " << exact(loss.focal_gamma) << ", focal_alpha: " << exact(loss.focal_alpha)
    << ", dice_weight: " << exact(loss.dice_weight) << "}\n";
  return y.str();
}

}  // namespace riw::riwnet
