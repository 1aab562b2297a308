#pragma once
// Map scores of `riwslam compare`: the pipeline's maps live in the world frame of the first
// processed velodyne frame and are built with the ESTIMATED poses, so the ground truth is the
// labelled scans of the fused keyframes at the same run's estimated velodyne poses (SA / DA
// measure the cleaning, not the drift).
#include <riw/datasets/kitti_sequence.hpp>

#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

#include "compare_run.hpp"

namespace riw::app {

/// The frames whose scans went into the map: the keyframes the fusion step took (the pipeline
/// skips keyframes closer than fusion_min_distance to the last fused one), named by the scans
/// the exporter wrote to maps/pcd/NNNNNN.pcd; all keyframes of the report when that is absent.
std::vector<size_t> fusedFrames(const std::string& map_dir, const PipelineRunOutput& run);

/// The labelled scans of the fused keyframes and the run's estimated velodyne poses of them
/// (world = first processed velodyne frame, the maps' frame), read once for all map scores.
struct FusedScans {
  std::vector<PointCloud> scans;
  std::vector<SE3> poses;
};

FusedScans loadFusedScans(const KittiSequence& seq, const PipelineRunOutput& run, const std::vector<size_t>& frames);

/// How a map is scored: on its own voxel grid (map-eval's default), or by the benchmark's rule.
enum class MapRule { kOwnVoxel, kRawPoints };

/// SA / DA / AA of the map file at `path` against the fused scans (only their points inside
/// camera 2's image when `camera_view` is not empty); nothing when the file is absent.
std::optional<MapScore> scoreMapFile(const std::string& path, const FusedScans& fused, const KittiCalibration& calib,
                                     const CompareOptions& o, const cv::Size& camera_view = {},
                                     MapRule rule = MapRule::kOwnVoxel);

}  // namespace riw::app
