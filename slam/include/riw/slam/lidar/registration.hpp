#pragma once
// Scan-to-map registration of LOAM's mapping stage (Zhang & Singh 2014, Sec. VI): edge points
// matched to lines and planar points to planes fitted to their k nearest map points, the pose
// solved with Ceres (Levenberg-Marquardt, robust loss, SE(3) as quaternion x R^3 manifold), and
// the association repeated until the pose stops moving. The sweep is deskewed inside the loop
// with the motion implied by the current estimate.
#include <riw/core/se3.hpp>
#include <riw/slam/lidar/features.hpp>
#include <riw/slam/lidar/local_map.hpp>

#include <string>
#include <vector>

namespace riw::slam::lidar {

struct RegistrationConfig {
  int max_iterations = 15;          // association + solve rounds
  int solver_iterations = 4;        // Levenberg-Marquardt iterations per round
  int neighbours = 5;               // k of the k-NN line/plane fits
  double max_neighbour_dist = 1.0;  // m; the k-th neighbour must be closer
  double line_eigen_ratio = 3.0;    // edge: largest eigenvalue > ratio * second
  double plane_max_deviation = 0.2; // m; every neighbour within this of the fitted plane
  /// Plane neighbourhoods must spread in 2-D: second / largest eigenvalue above this. Points
  /// along a single ring (a far ground arc) fit any plane through the arc and are rejected.
  double plane_min_spread = 0.01;
  std::string loss = "huber";       // huber | cauchy | none
  double loss_scale = 0.1;          // m
  double converge_translation = 5e-3;   // m; a round moving less than this (and ...)
  double converge_rotation_deg = 0.05;  // ... less than this) ends the loop
  int min_correspondences = 50;
  int num_threads = 2;
  /// Without a motion prior (the second frame) the association gate starts wide and narrows:
  /// these gates (m) are used for `coarse_rounds_each` rounds each before max_neighbour_dist.
  std::vector<double> coarse_gates{3.0, 1.5};
  int coarse_rounds_each = 2;
  double inlier_distance = 0.1;  // m; a residual this small counts as an inlier (for scoring)
  double usable_factor = 10.0;   // see RegistrationResult::usable
};

/// Motion model for deskewing inside the loop: the sensor moved from `previous_pose` to the
/// estimate over one sweep. Disabled -> points are used as measured.
struct DeskewModel {
  bool enabled = false;
  SE3 previous_pose;
  double reference = 0.5;  // sweep fraction the pose refers to
};

struct RegistrationResult {
  SE3 pose;               // T_map_sensor at the reference time
  int iterations = 0;     // association rounds run
  int solver_iterations = 0;
  int edge_matches = 0, plane_matches = 0;  // in the last round
  int inliers = 0;        // last round's residuals below inlier_distance at the final pose
  double final_cost = 0;
  bool converged = false;  // the last round moved less than the convergence thresholds
  /// Not converged but still trustworthy: enough correspondences and the last round moved less
  /// than usable_factor times the thresholds (slow convergence, not divergence).
  bool usable = false;
  double last_step_m = 0, last_step_deg = 0;
  std::string failure;  // why not converged ("" when converged)
};

/// Registers edge and planar features (sensor frame, with sweep times) to the map from
/// `initial` (T_map_sensor). has_prior = false selects the coarse-to-fine gates.
RegistrationResult registerToMap(const FeatureSet& edges, const FeatureSet& planes, const LocalMap& map,
                                 const SE3& initial, bool has_prior, const DeskewModel& deskew,
                                 const RegistrationConfig& config);

/// A line through k-NN map points by PCA (direction = principal eigenvector); `ok` false when
/// the points are not line-shaped (largest eigenvalue <= eigen_ratio * second).
struct LineFit {
  bool ok = false;
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();  // two points on the line, 0.1 m either side of the centroid
};
LineFit fitLine(const std::vector<Eigen::Vector3d>& points, double eigen_ratio);

/// A plane n . x + d = 0, |n| = 1, through the points by PCA (normal = eigenvector of the
/// smallest eigenvalue of their covariance); `ok` false when a point deviates more than
/// max_deviation from it or the points are close to collinear (middle eigenvalue below
/// min_spread times the largest).
struct PlaneFit {
  bool ok = false;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0;
};
PlaneFit fitPlane(const std::vector<Eigen::Vector3d>& points, double max_deviation, double min_spread = 0.01);

}  // namespace riw::slam::lidar
