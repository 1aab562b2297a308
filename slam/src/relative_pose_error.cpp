// Relative pose error, Sturm et al., "A Benchmark for the Evaluation of RGB-D SLAM Systems",
// IROS 2012, Eqs. (1)-(3): E_i = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j), RMSE of trans(E_i) and of the
// rotation angle of E_i over all pairs.
#include <riw/core/error.hpp>
#include <riw/slam/trajectory_metrics.hpp>

#include <cmath>
#include <limits>
#include <string>

namespace riw::slam {

namespace {

void checkSizes(const Trajectory& gt, const Trajectory& est) {
  if (gt.empty()) throw Error("trajectory evaluation: the ground truth has no poses");
  if (gt.size() != est.size())
    throw Error("trajectory evaluation: the ground truth has " + std::to_string(gt.size()) +
                " poses, the estimate " + std::to_string(est.size()));
}

/// Sums squared errors of the pairs and turns them into RMSEs.
class RpeAccumulator {
 public:
  void add(const Trajectory& gt, const Trajectory& est, size_t i, size_t j) {
    const SE3 error = (gt[i].inverse() * gt[j]).inverse() * (est[i].inverse() * est[j]);
    sum_t2_ += error.translation().squaredNorm();
    const double angle = rotationAngle(error.rotation());
    sum_r2_ += angle * angle;
    ++n_;
  }
  RpeResult result() const {
    RpeResult r;
    r.num_pairs = n_;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    r.trans_rmse_m = n_ ? std::sqrt(sum_t2_ / n_) : nan;
    r.rot_rmse_deg = n_ ? std::sqrt(sum_r2_ / n_) * 180.0 / M_PI : nan;
    return r;
  }

 private:
  double sum_t2_ = 0, sum_r2_ = 0;
  int n_ = 0;
};

}  // namespace

RpeResult relativePoseErrorFrames(const Trajectory& gt, const Trajectory& est, int delta_frames) {
  checkSizes(gt, est);
  if (delta_frames < 1) throw Error("trajectory evaluation: the RPE frame delta must be >= 1");
  RpeAccumulator acc;
  const size_t delta = static_cast<size_t>(delta_frames);
  for (size_t i = 0; i + delta < gt.size(); ++i) acc.add(gt, est, i, i + delta);
  return acc.result();
}

RpeResult relativePoseErrorDistance(const Trajectory& gt, const Trajectory& est, double delta_m) {
  checkSizes(gt, est);
  if (!(delta_m > 0) || !std::isfinite(delta_m))
    throw Error("trajectory evaluation: the RPE distance delta must be positive");
  const std::vector<double> dist = trajectoryDistances(gt);
  RpeAccumulator acc;
  for (size_t i = 0; i < gt.size(); ++i) {
    const int j = lastFrameFromSegmentLength(dist, static_cast<int>(i), delta_m);
    if (j < 0) break;  // dist is non-decreasing: no later start has an end either
    acc.add(gt, est, i, static_cast<size_t>(j));
  }
  return acc.result();
}

}  // namespace riw::slam
