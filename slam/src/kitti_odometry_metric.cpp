// The KITTI odometry benchmark metric, as the devkit's evaluate_odometry.cpp computes it
// (calcSequenceErrors, trajectoryDistances, lastFrameFromSegmentLength, rotationError,
// translationError, getStats, saveErrorPlots), in double precision instead of float.
#include <riw/core/error.hpp>
#include <riw/slam/trajectory_metrics.hpp>

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace riw::slam {

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

/// The devkit's rotationError: angle of E from its trace, clamped into acos' domain.
double rotationErrorRad(const Eigen::Matrix4d& E) {
  const double d = 0.5 * (E(0, 0) + E(1, 1) + E(2, 2) - 1.0);
  return std::acos(std::max(std::min(d, 1.0), -1.0));
}

/// The devkit's translationError: length of E's translation.
double translationErrorM(const Eigen::Matrix4d& E) { return E.block<3, 1>(0, 3).norm(); }

void checkInputs(const PoseMatrices& gt, const PoseMatrices& est, const KittiMetricConfig& config) {
  if (gt.empty()) throw Error("trajectory evaluation: the ground truth has no poses");
  if (gt.size() != est.size())
    throw Error("trajectory evaluation: the ground truth has " + std::to_string(gt.size()) +
                " poses, the estimate " + std::to_string(est.size()));
  if (config.step_frames < 1) throw Error("trajectory evaluation: step_frames must be >= 1");
  for (double len : config.lengths_m)
    if (!(len > 0) || !std::isfinite(len)) throw Error("trajectory evaluation: segment lengths must be positive");
  for (size_t i = 0; i < gt.size(); ++i)
    if (!gt[i].allFinite() || !est[i].allFinite())
      throw Error("trajectory evaluation: pose " + std::to_string(i) + " is not finite");
}

}  // namespace

std::vector<double> trajectoryDistances(const PoseMatrices& poses) {
  std::vector<double> dist;
  dist.reserve(poses.size());
  if (poses.empty()) return dist;
  dist.push_back(0.0);
  for (size_t i = 1; i < poses.size(); ++i)
    dist.push_back(dist.back() + (poses[i - 1].block<3, 1>(0, 3) - poses[i].block<3, 1>(0, 3)).norm());
  return dist;
}

std::vector<double> trajectoryDistances(const Trajectory& poses) {
  std::vector<double> dist;
  dist.reserve(poses.size());
  if (poses.empty()) return dist;
  dist.push_back(0.0);
  for (size_t i = 1; i < poses.size(); ++i)
    dist.push_back(dist.back() + (poses[i - 1].translation() - poses[i].translation()).norm());
  return dist;
}

int lastFrameFromSegmentLength(const std::vector<double>& dist, int first, double length) {
  if (first < 0 || static_cast<size_t>(first) >= dist.size()) return -1;
  // The devkit scans i = first, first+1, ... for dist[i] > dist[first] + length; dist is
  // non-decreasing, so upper_bound finds that same first frame in O(log n).
  const auto it = std::upper_bound(dist.begin() + first, dist.end(), dist[first] + length);
  return it == dist.end() ? -1 : static_cast<int>(it - dist.begin());
}

KittiMetricResult kittiOdometryMetric(const PoseMatrices& gt, const PoseMatrices& est,
                                      const KittiMetricConfig& config) {
  checkInputs(gt, est, config);
  const std::vector<double> dist = trajectoryDistances(gt);  // ground truth is the reference
  KittiMetricResult result;
  const int n = static_cast<int>(gt.size());
  for (int first = 0; first < n; first += config.step_frames) {
    for (double len : config.lengths_m) {
      const int last = lastFrameFromSegmentLength(dist, first, len);
      if (last == -1) continue;  // sequence not long enough
      const Eigen::Matrix4d delta_gt = gt[first].inverse() * gt[last];
      const Eigen::Matrix4d delta_est = est[first].inverse() * est[last];
      const Eigen::Matrix4d error = delta_est.inverse() * delta_gt;
      KittiSegmentError s;
      s.first_frame = first;
      s.last_frame = last;
      s.length_m = len;
      s.r_err = rotationErrorRad(error) / len;
      s.t_err = translationErrorM(error) / len;
      s.speed_mps = len / (config.frame_period_s * static_cast<double>(last - first + 1));
      result.segments.push_back(s);
    }
  }

  // getStats: plain mean over all segments of all lengths.
  result.num_segments = static_cast<int>(result.segments.size());
  double t_sum = 0, r_sum = 0;
  for (const auto& s : result.segments) {
    t_sum += s.t_err;
    r_sum += s.r_err;
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double count = static_cast<double>(result.num_segments);
  result.t_err_percent = result.num_segments ? 100.0 * t_sum / count : nan;
  result.r_err_deg_per_100m = result.num_segments ? 100.0 * kRadToDeg * r_sum / count : nan;

  // saveErrorPlots: the mean per nominal length (the devkit matches |len - length| < 1).
  for (double len : config.lengths_m) {
    KittiLengthAverage a;
    a.length_m = len;
    double t = 0, r = 0;
    for (const auto& s : result.segments)
      if (std::fabs(s.length_m - len) < 1.0) {
        t += s.t_err;
        r += s.r_err;
        ++a.num_segments;
      }
    a.t_err_percent = a.num_segments ? 100.0 * t / a.num_segments : nan;
    a.r_err_deg_per_100m = a.num_segments ? 100.0 * kRadToDeg * r / a.num_segments : nan;
    result.per_length.push_back(a);
  }
  return result;
}

KittiMetricResult kittiOdometryMetric(const Trajectory& gt, const Trajectory& est, const KittiMetricConfig& config) {
  PoseMatrices g, e;
  g.reserve(gt.size());
  e.reserve(est.size());
  for (const SE3& T : gt) g.push_back(T.matrix());
  for (const SE3& T : est) e.push_back(T.matrix());
  return kittiOdometryMetric(g, e, config);
}

}  // namespace riw::slam
