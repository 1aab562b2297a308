// The evaluation facade behind `riwslam eval`: all metrics of one estimate.
#include <riw/slam/trajectory_metrics.hpp>

namespace riw::slam {

TrajectoryEvaluation evaluateTrajectory(const Trajectory& gt, const Trajectory& est,
                                        const TrajectoryEvalConfig& config) {
  TrajectoryEvaluation e;
  e.kitti = kittiOdometryMetric(gt, est, config.kitti);  // validates sizes and finiteness first
  e.rpe_frame = relativePoseErrorFrames(gt, est, 1);
  e.rpe_delta = relativePoseErrorDistance(gt, est, config.rpe_delta_m);
  e.ate_se3 = absoluteTrajectoryError(gt, est, Alignment::SE3);
  if (config.with_sim3) e.ate_sim3 = absoluteTrajectoryError(gt, est, Alignment::Sim3);
  const std::vector<double> dist = trajectoryDistances(gt);
  e.gt_length_m = dist.empty() ? 0.0 : dist.back();
  return e;
}

}  // namespace riw::slam
