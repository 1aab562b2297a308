#pragma once
// Moving-object removal on a keyframe from the instance masks of image_2 (DV-LOAM front end
// with a motion segmenter): (a) a dilated exclusion mask for visual point sampling, (b) LiDAR
// points projecting into the mask are removed, (c) non-ground points are clustered and a whole
// cluster goes when most of its in-image points are masked, so a car that is half outside the
// camera's field of view is removed entirely, (d) everything removed is returned separately.
// A segmenter that sees the LiDAR (lidar-motion) also flags scan points directly; (b') removes
// those, inside the camera's view or not, and they seed (c) like masked points.
#include <riw/core/camera.hpp>
#include <riw/core/point_cloud.hpp>
#include <riw/slam/dynamic/ground.hpp>

#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

namespace riw {
class ConfigReader;
}

namespace riw::slam {

struct DynamicFilterConfig {
  int camera = 2;                    // KITTI camera whose masks are given (image_2)
  int visual_dilation_px = 5;        // dilation of the visual-sampling exclusion mask
  int lidar_dilation_px = 2;         // dilation of the mask the LiDAR points are tested against
  double min_depth = 0.5;            // m; points closer to the camera plane are not projected
  bool remove_masked_ground = true;  // false keeps ground points that project into a mask
  bool cluster_step = true;          // (c) on/off
  double cluster_tolerance = 0.4;    // m, Euclidean clustering distance (voxel size)
  double cluster_max_range = 80.0;   // m; points farther away are not clustered
  double cluster_mask_fraction = 0.5;   // remove a cluster when masked / in-image >= this
  int cluster_min_in_image = 5;      // ...and it has at least this many in-image points
  double cluster_max_extent = 20.0;  // m; larger clusters (merged with buildings) are kept
  GroundConfig ground;               // section "ground"

  /// Keys as the fields above; "ground" is a sub-section.
  void read(ConfigReader& section);
};

/// Why a point was removed.
enum class Removal : uint8_t { kKept = 0, kMask = 1, kCluster = 2, kPointFlag = 3 };

struct DynamicFilterCounts {
  size_t input = 0;             // points in the scan
  size_t in_image = 0;          // points projecting into the image
  size_t ground = 0;            // points classified as ground
  size_t mask_removed = 0;      // removed by the mask step (b)
  size_t cluster_removed = 0;   // removed additionally by the cluster step (c)
  size_t flag_removed = 0;      // flagged by the segmenter (InstanceMasks::moving_points), not masked
  size_t clusters_tested = 0;   // clusters touching a mask
  size_t clusters_removed = 0;  // of those, removed
  size_t removed() const { return mask_removed + cluster_removed + flag_removed; }
};

struct DynamicFilterResult {
  std::vector<Removal> removal;  // one per input point
  PointCloud kept;               // static points (input order, labels copied)
  PointCloud removed;            // removed points, dynamic = 1 for all
  cv::Mat visual_exclusion;      // CV_8UC1, 255 where visual points must not be sampled
  DynamicFilterCounts counts;
  double mask_ms = 0, ground_ms = 0, cluster_ms = 0;
};

class DynamicFilter {
 public:
  /// image_size is the size of the camera's images (and of the masks given to filter()).
  DynamicFilter(const DynamicFilterConfig& config, const KittiCalibration& calibration, cv::Size image_size);

  /// Runs (a)-(d) on a scan in the velodyne frame. Empty masks remove nothing. Masks of another
  /// size than the image, or moving_points of another size than the scan, throw riw::Error.
  /// Non-finite points are kept untouched.
  DynamicFilterResult filter(const PointCloud& scan, const InstanceMasks& masks) const;

  /// (a) alone: the dilated binary mask (zeros of the image size when masks are empty).
  cv::Mat visualExclusionMask(const InstanceMasks& masks) const;

  /// Pixel (u, v) of a velodyne point in the image, or false when behind or outside.
  bool projectToPixel(const Eigen::Vector3f& p_velo, int& u, int& v) const;

  const DynamicFilterConfig& config() const { return config_; }

 private:
  DynamicFilterConfig config_;
  Eigen::Matrix<float, 3, 4> projection_;  // P_cam * Tr (velodyne -> homogeneous pixel)
  cv::Size image_size_;
};

/// Sets scan.dynamic from a filter result (1 for removed points, 0 otherwise).
void markDynamic(PointCloud& scan, const DynamicFilterResult& result);

}  // namespace riw::slam
