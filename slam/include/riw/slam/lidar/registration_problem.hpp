#pragma once
// One round's least-squares problem of the scan-to-map registration: a robustified point-to-line
// (LOAM Eq. 2) and point-to-plane (Eq. 3) residual per correspondence, analytic Jacobians, over
// the pose T_map_sensor as a quaternion x R^3 manifold, solved by Levenberg-Marquardt (Ceres).
#include <riw/core/se3.hpp>
#include <riw/slam/lidar/correspondences.hpp>
#include <riw/slam/lidar/cost_functors.hpp>

#include <ceres/ceres.h>
#include <ceres/manifold.h>
#include <ceres/product_manifold.h>

#include <memory>
#include <string>

namespace riw::slam::lidar {

class RegistrationProblem {
 public:
  /// loss: "huber" | "cauchy" | anything else for plain least squares; loss_scale in metres.
  RegistrationProblem(const SE3& initial, const std::string& loss, double loss_scale);
  RegistrationProblem(const RegistrationProblem&) = delete;
  RegistrationProblem& operator=(const RegistrationProblem&) = delete;

  /// Adds a residual per matched point. The points and matches must outlive the problem.
  void addResiduals(const std::vector<Eigen::Vector3d>& edge_points, const std::vector<Eigen::Vector3d>& plane_points,
                    const Correspondences& matches);
  int numResiduals() const { return residuals_; }

  struct Solution {
    bool usable = false;  // Ceres' IsSolutionUsable
    int iterations = 0;   // LM iterations
    double final_cost = 0;
    std::string message;  // Ceres' summary message
  };
  /// Runs LM from the current pose (at most max_iterations); the pose moves to the solution.
  Solution solve(int max_iterations, int threads);
  SE3 pose() const { return blockToPose(block_); }
  /// Residuals shorter than inlier_distance at the current pose (to compare registrations from
  /// different initial guesses).
  int countInliers(double inlier_distance) const;

 private:
  // Declared before problem_: the problem refers to them and is destroyed first.
  ceres::ProductManifold<ceres::EigenQuaternionManifold, ceres::EuclideanManifold<3>> manifold_;
  std::unique_ptr<ceres::LossFunction> loss_;
  double block_[kPoseBlockSize];
  std::unique_ptr<ceres::Problem> problem_;
  const std::vector<Eigen::Vector3d>* edge_points_ = nullptr;
  const std::vector<Eigen::Vector3d>* plane_points_ = nullptr;
  const Correspondences* matches_ = nullptr;
  int residuals_ = 0;
};

}  // namespace riw::slam::lidar
