#pragma once
// Trajectory metrics: the KITTI odometry devkit metric (Geiger et al., CVPR 2012, devkit
// evaluate_odometry.cpp), relative pose error (RPE) and absolute trajectory error (ATE) after
// Umeyama alignment (Sturm et al., IROS 2012; Umeyama, PAMI 1991). All in double precision.
//
// Trajectories are T_world_cam per frame, index-aligned: ground truth and estimate must have the
// same number of poses. Every function throws riw::Error when they do not, or when empty.
#include <riw/core/se3.hpp>

#include <vector>

namespace riw::slam {

using Trajectory = std::vector<SE3>;
/// The devkit works on the raw 4x4 matrices read from the files; so can we.
using PoseMatrices = std::vector<Eigen::Matrix4d>;

// ---------------------------------------------------------------------------------------------
// KITTI devkit metric
// ---------------------------------------------------------------------------------------------

struct KittiMetricConfig {
  std::vector<double> lengths_m{100, 200, 300, 400, 500, 600, 700, 800};  // devkit `lengths`
  int step_frames = 10;          // devkit `step_size`: a segment starts every 10th frame
  double frame_period_s = 0.1;   // devkit's speed assumes 10 Hz
};

/// One devkit segment (a line of the devkit's errors/XX.txt).
struct KittiSegmentError {
  int first_frame = 0, last_frame = 0;
  double length_m = 0;   // nominal length (the divisor)
  double t_err = 0;      // |translation of E| / length, metres per metre
  double r_err = 0;      // angle of E / length, radians per metre
  double speed_mps = 0;  // length / (frame_period * (last - first + 1)), as the devkit
};

/// Mean errors of the segments of one nominal length (the devkit's *_tl / *_rl plot data).
struct KittiLengthAverage {
  double length_m = 0;
  int num_segments = 0;
  double t_err_percent = 0;       // NaN when num_segments == 0
  double r_err_deg_per_100m = 0;  // NaN when num_segments == 0
};

struct KittiMetricResult {
  double t_err_percent = 0;       // plain mean of t_err over all segments, * 100
  double r_err_deg_per_100m = 0;  // plain mean of r_err, rad/m -> deg/100 m
  int num_segments = 0;           // 0 when the ground truth is shorter than the shortest length
  std::vector<KittiSegmentError> segments;
  std::vector<KittiLengthAverage> per_length;  // one entry per configured length, in order
};

/// Cumulative path length along the trajectory, dist[0] = 0 (devkit trajectoryDistances).
std::vector<double> trajectoryDistances(const Trajectory& poses);
std::vector<double> trajectoryDistances(const PoseMatrices& poses);

/// First frame i >= first with dist[i] > dist[first] + length, or -1 (devkit
/// lastFrameFromSegmentLength; a binary search, which returns the same frame since dist is
/// non-decreasing).
int lastFrameFromSegmentLength(const std::vector<double>& dist, int first, double length);

/// The devkit metric: for every start frame (every step_frames) and length, the segment ends at
/// lastFrameFromSegmentLength on the ground-truth distances; the segment error is
///   E = (inv(P_a) P_b)^-1 (inv(G_a) G_b)      (P estimate, G ground truth)
/// with t_err = |t(E)| / length and r_err = acos(clamp((trace(R(E)) - 1) / 2, -1, 1)) / length.
KittiMetricResult kittiOdometryMetric(const Trajectory& gt, const Trajectory& est,
                                      const KittiMetricConfig& config = {});
/// Same on raw matrices (what the devkit reads: not re-orthonormalised, general 4x4 inverse).
KittiMetricResult kittiOdometryMetric(const PoseMatrices& gt, const PoseMatrices& est,
                                      const KittiMetricConfig& config = {});

// ---------------------------------------------------------------------------------------------
// Relative pose error (Sturm et al. 2012, Eq. 1): E_i = (G_i^-1 G_j)^-1 (P_i^-1 P_j)
// ---------------------------------------------------------------------------------------------

struct RpeResult {
  double trans_rmse_m = 0;   // sqrt(mean |t(E_i)|^2)
  double rot_rmse_deg = 0;   // sqrt(mean angle(E_i)^2), degrees
  int num_pairs = 0;         // 0 -> both RMSEs are NaN
};

/// Pairs (i, i + delta_frames) for every i; delta_frames = 1 is the frame-to-frame RPE.
RpeResult relativePoseErrorFrames(const Trajectory& gt, const Trajectory& est, int delta_frames = 1);
/// Pairs (i, j) for every i, j = lastFrameFromSegmentLength(gt distances, i, delta_m).
RpeResult relativePoseErrorDistance(const Trajectory& gt, const Trajectory& est, double delta_m = 100.0);

// ---------------------------------------------------------------------------------------------
// Absolute trajectory error after Umeyama alignment
// ---------------------------------------------------------------------------------------------

/// x -> scale * R x + t.
struct Similarity3 {
  double scale = 1;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return scale * (rotation * x) + translation; }
};

/// Least-squares (s, R, t) minimising sum |target_i - (s R source_i + t)|^2 (Umeyama 1991,
/// Eqs. 38-42); with_scale = false fixes s = 1 (SE(3) alignment). R is always a proper
/// rotation. Throws riw::Error when the sizes differ, are empty, or the source has no spread
/// and with_scale is set.
Similarity3 umeyamaAlignment(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
                             bool with_scale);

enum class Alignment { SE3, Sim3 };

struct AteResult {
  double rmse_m = 0;  // sqrt(mean |g_i - S p_i|^2) over all frames
  double mean_m = 0, max_m = 0;
  Similarity3 alignment;  // S, mapping estimate positions onto ground truth
};

AteResult absoluteTrajectoryError(const Trajectory& gt, const Trajectory& est, Alignment alignment = Alignment::SE3);

// ---------------------------------------------------------------------------------------------
// Everything `riwslam eval` reports for one estimate
// ---------------------------------------------------------------------------------------------

struct TrajectoryEvalConfig {
  KittiMetricConfig kitti;
  double rpe_delta_m = 100.0;
  bool with_sim3 = false;  // also report ATE after Sim(3) alignment
};

struct TrajectoryEvaluation {
  KittiMetricResult kitti;
  RpeResult rpe_frame, rpe_delta;
  AteResult ate_se3;
  AteResult ate_sim3;  // only filled when config.with_sim3
  double gt_length_m = 0;
};

TrajectoryEvaluation evaluateTrajectory(const Trajectory& gt, const Trajectory& est,
                                        const TrajectoryEvalConfig& config = {});

}  // namespace riw::slam
