#pragma once
// Output of `riwslam compare`: the text table, compare.json and the trajectory plot without
// ground truth (with it, writeEvalPlots of eval_report.hpp).
#include <riw/datasets/kitti_sequence.hpp>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "compare_run.hpp"
#include "eval_report.hpp"

namespace riw::app {

/// The table of compare.txt: trajectory metrics (with ground truth), map scores (with labels),
/// ms per frame and keyframes per segmenter, then the mean ms per call of each stage.
std::string formatCompareTable(const CompareOptions& o, const KittiSequence& seq, const std::vector<SegmenterRun>& runs,
                               const EvalReportInput* eval);

/// compare.json:
/// {
///   "sequence": str, "mode": str, "image_variant": str, "first_frame": int, "frames": int,
///   "ground_truth": {"file": str, "num_poses": int, "length_m": num} | null,
///   "config": {"segment_lengths_m": [num], "step_frames": int, "rpe_delta_m": num,
///              "map_tolerance_m": num, "map_max_range_m": num},
///   "segmenters": {                      // in --segmenters order
///     NAME: {
///       "dir": str,
///       t_err_percent, r_err_deg_per_100m, num_segments, rpe_*, ate_*, per_length   // as eval --json
///                                                                    // (absent without ground truth)
///       "SA", "DA", "AA": num (percent, map_cleaned.pcd; null without labels),
///       "SA_accumulated", "DA_accumulated", "AA_accumulated": num (map_accumulated.pcd),
///       "SA_raw_rule", "DA_raw_rule": num (map_cleaned.pcd under DynamicMap_Benchmark's rule: raw
///                       ground-truth points, kept when a map point lies within map_tolerance_m),
///       "SA_full", "DA_full": num (map_cleaned_full.pcd, the full-resolution map, same rule),
///       "SA_camera_view", "DA_camera_view": num (map_cleaned.pcd vs the ground-truth points
///                       inside camera 2's image; visual-lidar mode only, else null),
///       "map_frames": [int] (the fused keyframes: the scans in the map and in its ground truth),
///       "map_cleaned": {file, voxel_m, map_points, gt_static, gt_dynamic, static_kept,
///                       dynamic_removed, SA, DA, AA, HA} | null, "map_accumulated", "map_cleaned_camera_view",
///                       "map_cleaned_raw_rule", "map_cleaned_full": same,
///       "mean_frame_ms": num, "wall_time_s": num, "keyframes": int,
///       "stage_mean_ms": {STAGE: num}   // foreground stages, and "bg:STAGE" for background ones
///       "dynamic_points": {mask_removed, cluster_removed, flag_removed, labelled}
///     }
///   }
/// }
/// NaN (e.g. no segment long enough) is written as null.
nlohmann::ordered_json compareJson(const CompareOptions& o, const KittiSequence& seq,
                                   const std::vector<SegmenterRun>& runs, const EvalReportInput* eval);

/// Without ground truth: the estimates' top view only (x right, z forward, as writeEvalPlots).
void writeTrajectoryPlot(const std::string& path, const std::vector<SegmenterRun>& runs);

}  // namespace riw::app
