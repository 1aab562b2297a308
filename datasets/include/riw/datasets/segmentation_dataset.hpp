#pragma once
// Frame pairs (t, t+1) with frame t's moving-instance masks, the input RiWNet trains and is
// scored on. One index over any number of dataset roots of three kinds:
//   - `riwslam synth-dataset` output (dataset.json + subsets/<subset>_<split>.txt),
//   - Virtual KITTI 2 (SceneXX/<variation>/frames/...; moving masks from object motion),
//   - KITTI-layout sequences with moving_masks_2/ (e.g. `riwslam autolabel` output, real images
//     with pseudo masks): a sequences/ root or one sequence directory.
// Samples are listed at open and loaded one at a time.
#include <opencv2/core.hpp>

#include <cstddef>
#include <string>
#include <vector>

namespace riw {

/// The paper's weather subsets. illumination = sunset + morning + overcast.
const std::vector<std::string>& segmentationSubsets();  // all, clear, fog, rain, illumination

/// The subset a sample variant belongs to: sunset, morning and overcast -> illumination;
/// clear, fog and rain -> themselves; any other variant names its own group.
std::string subsetOfVariant(const std::string& variant);

struct SegmentationSample {
  std::string image_t, image_t1;  // image paths
  std::string mask_t;             // moving-mask path (synth / KITTI layout), empty for VKITTI2
  std::string vkitti_variation;   // VKITTI2 variation dir (masks from object motion), else empty
  size_t vkitti_frame = 0;
  std::string variant;            // clear, fog, rain, sunset, morning, overcast, ...
  std::string scene;              // "root:SS" or "root:SceneXX/variation": pairs never cross it
  size_t frame = 0;               // index of frame t in its scene
};

/// A loaded sample: BGR images of equal size and frame t's moving instance ids (CV_16UC1).
struct SegmentationPair {
  cv::Mat image_t, image_t1, mask_t;
};

struct SegmentationDatasetOptions {
  std::string subset = "all";   // one of segmentationSubsets()
  std::string split = "train";  // train, test or all
  /// Share of each scene's last frames that is test, for the kinds without split lists
  /// (VKITTI2, KITTI layout); synth-dataset roots use their own lists.
  double test_fraction = 0.290323;
};

class SegmentationDataset {
 public:
  /// Opens a root of any of the three kinds (detected from its contents). Throws riw::Error
  /// naming the path when it is none of them, a list line is malformed, a listed image or mask
  /// is missing, or the selection is empty.
  static SegmentationDataset open(const std::string& root, const SegmentationDatasetOptions& options = {});

  /// Adds every sample of another dataset (training on several roots).
  void append(const SegmentationDataset& other);

  size_t size() const { return samples_.size(); }
  bool empty() const { return samples_.empty(); }
  const SegmentationSample& sample(size_t i) const { return samples_.at(i); }
  const std::vector<SegmentationSample>& samples() const { return samples_; }

  /// Reads a sample's images and mask. Throws riw::Error naming the file on unreadable images,
  /// size mismatches or a mask that is not 16-bit / 8-bit single channel.
  SegmentationPair load(size_t i) const;

 private:
  std::vector<SegmentationSample> samples_;
};

/// The frame paired with frame t in a scene of n frames: t + 1, or t - 1 for the last frame
/// (the network wants a neighbour; the last frame has no successor).
size_t pairedFrame(size_t t, size_t n);

}  // namespace riw
