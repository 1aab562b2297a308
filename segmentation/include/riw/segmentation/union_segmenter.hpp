#pragma once
// The `union` segmenter: several segmenters on the same keyframe, their instances merged, e.g. a
// network that sees cars in the image and the LiDAR that sees them move
// (`--segmenter union --segmenter-option members=riwnet,lidar-motion`). A member that throws
// is reported as a warning and the others' masks are used: one plugin's failure must not stop
// a run.
#include <riw/segmentation/motion_segmenter.hpp>

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace riw {

struct UnionMember {
  std::string name;
  std::unique_ptr<MotionSegmenter> segmenter;
};

/// Merges instance masks of several segmenters into one id image (all of `parts` of one size,
/// CV_16UC1; empty ones are skipped). Instances are taken in order; one whose overlap with an
/// instance already taken, |A n B| / min(|A|, |B|), reaches `merge_overlap` joins the instance
/// it overlaps most (its pixels are added, the score is the larger); others get a new id.
/// Pixels already owned keep their owner. Per-point moving flags are OR-ed over the parts
/// that have `points` of them (a part with another number is ignored).
InstanceMasks mergeInstances(const std::vector<InstanceMasks>& parts, double merge_overlap, size_t points = 0);

class UnionSegmenter final : public MotionSegmenter {
 public:
  using WarningSink = std::function<void(const std::string&)>;
  /// `warn` receives one line per member failure (default: stderr; a message repeated by the
  /// same member is printed the first time only).
  UnionSegmenter(std::vector<UnionMember> members, double merge_overlap = 0.5, WarningSink warn = {});
  std::string name() const override { return "union"; }
  SegmenterNeeds needs() const override;
  InstanceMasks segment(const cv::Mat& image_t, const cv::Mat& image_t1, const SegmentationContext& ctx) override;
  /// Failures so far per member name.
  const std::map<std::string, size_t>& failures() const { return failures_; }

 private:
  std::vector<UnionMember> members_;
  double merge_overlap_;
  WarningSink warn_;
  std::map<std::string, size_t> failures_;
  std::map<std::string, std::string> last_message_;
};

/// Adds "union" to `registry`, with a copy of the registry as it is now to create the members:
/// register it after every other plugin. Options: members=A,B,... (required), merge_overlap=X,
/// A.KEY=VALUE for member A; threads=N goes to every member; other keys go to every member too.
void registerUnionSegmenter(SegmenterRegistry& registry);

}  // namespace riw
