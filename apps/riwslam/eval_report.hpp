#pragma once
// Output of `riwslam eval`: the text table, the JSON document and the PNG plots.
#include <riw/core/se3.hpp>
#include <riw/slam/trajectory_metrics.hpp>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace riw::app {

/// One evaluated estimate, in command-line order.
struct EvaluatedEstimate {
  std::string name, file;
  slam::Trajectory poses;
  slam::TrajectoryEvaluation metrics;
};

struct EvalReportInput {
  std::string gt_file;
  slam::Trajectory gt;
  slam::TrajectoryEvalConfig config;
  std::vector<EvaluatedEstimate> estimates;
};

/// The aligned text table (one row per estimate) with a header line about the ground truth.
std::string formatEvalTable(const EvalReportInput& in);

/// The JSON document of `riwslam eval --json`. Layout (stable; NaN, e.g. no segment long
/// enough, is written as null):
/// {
///   "ground_truth": {"file": str, "num_poses": int, "length_m": num},
///   "config": {"segment_lengths_m": [num], "step_frames": int, "rpe_delta_m": num, "sim3": bool},
///   "estimates": {                      // keys are the estimate names, in command-line order
///     NAME: {
///       "file": str,
///       "t_err_percent": num, "r_err_deg_per_100m": num, "num_segments": int,   // KITTI devkit
///       "rpe_frame_trans_rmse_m": num, "rpe_frame_rot_rmse_deg": num, "rpe_frame_num_pairs": int,
///       "rpe_delta_trans_rmse_m": num, "rpe_delta_rot_rmse_deg": num, "rpe_delta_num_pairs": int,
///       "ate_rmse_m": num, "ate_mean_m": num, "ate_max_m": num,                 // SE(3)-aligned
///       "ate_sim3_rmse_m": num, "ate_sim3_scale": num,                          // only with --sim3
///       "per_length": [{"length_m": num, "num_segments": int,
///                       "t_err_percent": num, "r_err_deg_per_100m": num}]     // devkit *_tl/_rl
///     }
///   }
/// }
nlohmann::ordered_json evalJson(const EvalReportInput& in);

/// Writes DIR/trajectories.png (top view: x right, z forward, of camera 0 in the world frame),
/// DIR/translation_error.png and DIR/rotation_error.png (error versus segment length; lengths
/// with at least 3 segments, as the devkit plots). Returns the paths written.
std::vector<std::string> writeEvalPlots(const std::string& dir, const EvalReportInput& in);

}  // namespace riw::app
