// SegmentationDataset: the three root kinds (synth-dataset, Virtual KITTI 2, KITTI layout with
// moving_masks_2) listed as frame pairs.
#include <riw/core/error.hpp>
#include <riw/datasets/kitti_io.hpp>
#include <riw/datasets/segmentation_dataset.hpp>
#include <riw/datasets/vkitti2.hpp>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

namespace fs = std::filesystem;

namespace riw {

namespace {

bool isDir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}
bool isFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

/// Variants a subset selects; empty = every variant.
std::set<std::string> subsetVariants(const std::string& subset) {
  if (subset == "all") return {};
  if (subset == "illumination") return {"sunset", "morning", "overcast"};
  return {subset};
}

void checkOptions(const std::string& root, const SegmentationDatasetOptions& o) {
  const auto& subsets = segmentationSubsets();
  if (std::find(subsets.begin(), subsets.end(), o.subset) == subsets.end())
    throw Error(root + ": unknown subset '" + o.subset + "' (known: all, clear, fog, rain, illumination)");
  if (o.split != "train" && o.split != "test" && o.split != "all")
    throw Error(root + ": unknown split '" + o.split + "' (known: train, test, all)");
  if (!(o.test_fraction > 0 && o.test_fraction < 1))
    throw Error(root + ": test_fraction must be in (0, 1), got " + std::to_string(o.test_fraction));
}

/// Frames [begin, end) of a scene of n frames in a split (the last round(n * f) are test).
std::pair<size_t, size_t> splitRange(size_t n, const std::string& split, double test_fraction) {
  const size_t test = std::min(n, static_cast<size_t>(std::lround(static_cast<double>(n) * test_fraction)));
  if (split == "train") return {0, n - test};
  if (split == "test") return {n - test, n};
  return {0, n};
}

size_t countFiles(const fs::path& dir, const std::string& ext) {
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ext) ++n;
  return n;
}

// ---- synth-dataset ------------------------------------------------------------------------

std::string variantDir(const std::string& variant) { return variant == "clear" ? "image_2" : "image_2_" + variant; }

std::vector<SegmentationSample> openSynth(const fs::path& root, const SegmentationDatasetOptions& o) {
  std::vector<std::string> lists;
  if (o.split == "all")
    lists = {"train", "test"};
  else
    lists = {o.split};
  // Frames per sequence, to pair the last frame with its predecessor.
  std::map<std::string, size_t> frames_of;
  std::vector<SegmentationSample> out;
  for (const std::string& split : lists) {
    const fs::path list = root / "subsets" / (o.subset + "_" + split + ".txt");
    std::ifstream in(list);
    if (!in) throw Error(list.string() + ": cannot open the subset list");
    std::string line;
    size_t line_no = 0;
    while (std::getline(in, line)) {
      ++line_no;
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      std::istringstream ls(line);
      std::string seq, frame, variant, extra;
      if (!(ls >> seq >> frame >> variant) || (ls >> extra) || frame.size() != 6 ||
          frame.find_first_not_of("0123456789") != std::string::npos)
        throwFileError(list.string(), line_no, "expected 'SS NNNNNN variant', got '" + line + "'");
      const fs::path seq_dir = root / "sequences" / seq;
      auto it = frames_of.find(seq);
      if (it == frames_of.end()) {
        if (!isDir(seq_dir / "image_2")) throwFileError(list.string(), line_no, "no sequence " + seq_dir.string());
        it = frames_of.emplace(seq, countFiles(seq_dir / "image_2", ".png")).first;
      }
      SegmentationSample s;
      s.frame = std::stoul(frame);
      if (s.frame >= it->second)
        throwFileError(list.string(), line_no, "frame " + frame + " beyond the " + std::to_string(it->second) +
                                                   " images of " + (seq_dir / "image_2").string());
      const fs::path images = seq_dir / variantDir(variant);
      s.image_t = (images / (frame + ".png")).string();
      s.image_t1 = (images / (kitti::frameName(pairedFrame(s.frame, it->second)) + ".png")).string();
      s.mask_t = (seq_dir / "moving_masks_2" / (frame + ".png")).string();
      s.variant = variant;
      s.scene = root.string() + ":" + seq;
      for (const std::string* p : {&s.image_t, &s.image_t1, &s.mask_t})
        if (!isFile(*p)) throwFileError(list.string(), line_no, "missing " + *p);
      out.push_back(std::move(s));
    }
  }
  return out;
}

// ---- Virtual KITTI 2 -----------------------------------------------------------------------

/// Our subset names for VKITTI2 variations (clone is the clear one; the rotated-camera
/// variations 15/30-deg-left/right count as clear weather too).
std::string vkittiVariant(const std::string& variation) {
  if (variation == "clone" || variation.find("deg") != std::string::npos) return "clear";
  return variation;  // fog, rain, morning, sunset, overcast
}

std::vector<SegmentationSample> openVkitti2(const fs::path& root, const SegmentationDatasetOptions& o) {
  const std::set<std::string> wanted = subsetVariants(o.subset);
  std::vector<fs::path> scenes;
  for (const auto& e : fs::directory_iterator(root))
    if (e.is_directory() && std::regex_match(e.path().filename().string(), std::regex("Scene[0-9]+")))
      scenes.push_back(e.path());
  std::sort(scenes.begin(), scenes.end());
  std::vector<SegmentationSample> out;
  for (const fs::path& scene : scenes) {
    std::vector<fs::path> variations;
    for (const auto& e : fs::directory_iterator(scene))
      if (e.is_directory()) variations.push_back(e.path());
    std::sort(variations.begin(), variations.end());
    for (const fs::path& var : variations) {
      const std::string variant = vkittiVariant(var.filename().string());
      if (!wanted.empty() && !wanted.count(variant)) continue;
      const vkitti2::Scene sc = vkitti2::Scene::open(var.string());
      const size_t n = sc.size();
      const auto [begin, end] = splitRange(n, o.split, o.test_fraction);
      for (size_t t = begin; t < end; ++t) {
        SegmentationSample s;
        s.image_t = sc.rgbPath(t);
        s.image_t1 = sc.rgbPath(pairedFrame(t, n));
        s.vkitti_variation = var.string();
        s.vkitti_frame = t;
        s.variant = variant;
        s.scene = root.string() + ":" + scene.filename().string() + "/" + var.filename().string();
        s.frame = t;
        out.push_back(std::move(s));
      }
    }
  }
  return out;
}

// ---- KITTI layout with moving_masks_2 ------------------------------------------------------

std::vector<SegmentationSample> openKittiLayout(const std::vector<fs::path>& sequences,
                                                const SegmentationDatasetOptions& o) {
  std::vector<SegmentationSample> out;
  if (!subsetVariants(o.subset).empty() && o.subset != "clear") return out;  // real images are "clear"
  for (const fs::path& seq : sequences) {
    const fs::path masks = seq / "moving_masks_2";
    if (!isDir(masks)) throw Error(seq.string() + ": no moving_masks_2/ folder (nothing to train or score on)");
    const size_t n = countFiles(seq / "image_2", ".png");
    const auto [begin, end] = splitRange(n, o.split, o.test_fraction);
    for (size_t t = begin; t < end; ++t) {
      SegmentationSample s;
      s.image_t = (seq / "image_2" / (kitti::frameName(t) + ".png")).string();
      s.image_t1 = (seq / "image_2" / (kitti::frameName(pairedFrame(t, n)) + ".png")).string();
      s.mask_t = (masks / (kitti::frameName(t) + ".png")).string();
      s.variant = "clear";
      s.scene = seq.string();
      s.frame = t;
      for (const std::string* p : {&s.image_t, &s.image_t1, &s.mask_t})
        if (!isFile(*p)) throw Error(*p + ": missing (frames of " + seq.string() + " must be 0.." +
                                     std::to_string(n - 1) + " in image_2/ and moving_masks_2/)");
      out.push_back(std::move(s));
    }
  }
  return out;
}

cv::Mat readImage(const std::string& path) {
  cv::Mat m = cv::imread(path, cv::IMREAD_COLOR);
  if (m.empty()) throw Error(path + ": cannot read the image");
  return m;
}

}  // namespace

const std::vector<std::string>& segmentationSubsets() {
  static const std::vector<std::string> kSubsets = {"all", "clear", "fog", "rain", "illumination"};
  return kSubsets;
}

std::string subsetOfVariant(const std::string& variant) {
  for (const std::string& v : subsetVariants("illumination"))
    if (v == variant) return "illumination";
  return variant;
}

size_t pairedFrame(size_t t, size_t n) {
  if (n < 2) return t;
  return t + 1 < n ? t + 1 : t - 1;
}

SegmentationDataset SegmentationDataset::open(const std::string& root_path, const SegmentationDatasetOptions& options) {
  checkOptions(root_path, options);
  const fs::path root(root_path);
  if (!isDir(root)) throw Error(root_path + ": no such dataset folder");
  SegmentationDataset d;
  bool has_scenes = false;
  for (const auto& e : fs::directory_iterator(root))
    if (e.is_directory() && std::regex_match(e.path().filename().string(), std::regex("Scene[0-9]+"))) has_scenes = true;
  if (isFile(root / "dataset.json") && isDir(root / "subsets")) {
    d.samples_ = openSynth(root, options);
  } else if (has_scenes) {
    d.samples_ = openVkitti2(root, options);
  } else if (isDir(root / "image_2")) {
    d.samples_ = openKittiLayout({root}, options);
  } else if (isDir(root / "sequences")) {
    std::vector<fs::path> seqs;
    for (const auto& e : fs::directory_iterator(root / "sequences"))
      if (e.is_directory()) seqs.push_back(e.path());
    std::sort(seqs.begin(), seqs.end());
    d.samples_ = openKittiLayout(seqs, options);
  } else {
    throw Error(root_path +
                ": not a segmentation dataset (expected synth-dataset output with dataset.json and subsets/, "
                "Virtual KITTI 2 SceneXX/ folders, or KITTI sequences with image_2/ and moving_masks_2/)");
  }
  if (d.samples_.empty())
    throw Error(root_path + ": no samples for subset '" + options.subset + "', split '" + options.split + "'");
  return d;
}

void SegmentationDataset::append(const SegmentationDataset& other) {
  samples_.insert(samples_.end(), other.samples_.begin(), other.samples_.end());
}

SegmentationPair SegmentationDataset::load(size_t i) const {
  const SegmentationSample& s = samples_.at(i);
  SegmentationPair p;
  p.image_t = readImage(s.image_t);
  p.image_t1 = readImage(s.image_t1);
  if (p.image_t1.size() != p.image_t.size())
    throw Error(s.image_t1 + ": size differs from " + s.image_t);
  if (!s.vkitti_variation.empty()) {
    // Opening a variation parses its text ground truth: fine per sample at training speed.
    p.mask_t = vkitti2::Scene::open(s.vkitti_variation).loadMovingMasks(s.vkitti_frame).ids;
  } else {
    cv::Mat m = cv::imread(s.mask_t, cv::IMREAD_UNCHANGED);
    if (m.empty()) throw Error(s.mask_t + ": cannot read the mask");
    if (m.channels() != 1 || (m.depth() != CV_16U && m.depth() != CV_8U))
      throw Error(s.mask_t + ": a moving mask must be a single-channel 8- or 16-bit PNG");
    m.convertTo(p.mask_t, CV_16U);
  }
  if (p.mask_t.size() != p.image_t.size()) throw Error(s.mask_t + ": mask size differs from " + s.image_t);
  return p;
}

}  // namespace riw
