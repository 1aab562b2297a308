#include <riw/slam/lidar/analytic_costs.hpp>
#include <riw/slam/lidar/registration_problem.hpp>

#include <algorithm>

namespace riw::slam::lidar {
namespace {

std::unique_ptr<ceres::LossFunction> makeLoss(const std::string& name, double scale) {
  if (name == "huber") return std::make_unique<ceres::HuberLoss>(scale);
  if (name == "cauchy") return std::make_unique<ceres::CauchyLoss>(scale);
  return nullptr;
}

}  // namespace

RegistrationProblem::RegistrationProblem(const SE3& initial, const std::string& loss, double loss_scale)
    : loss_(makeLoss(loss, loss_scale)) {
  poseToBlock(initial, block_);
  ceres::Problem::Options options;
  options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  options.disable_all_safety_checks = true;
  problem_ = std::make_unique<ceres::Problem>(options);
  problem_->AddParameterBlock(block_, kPoseBlockSize, &manifold_);
}

void RegistrationProblem::addResiduals(const std::vector<Eigen::Vector3d>& edge_points,
                                       const std::vector<Eigen::Vector3d>& plane_points,
                                       const Correspondences& matches) {
  edge_points_ = &edge_points;
  plane_points_ = &plane_points;
  matches_ = &matches;
  for (size_t i = 0; i < matches.edges.size(); ++i) {
    const EdgeMatch& m = matches.edges[i];
    if (!m.ok) continue;
    problem_->AddResidualBlock(new PointToLineCost(edge_points[i], m.a, m.b), loss_.get(), block_);
    ++residuals_;
  }
  for (size_t i = 0; i < matches.planes.size(); ++i) {
    const PlaneMatch& m = matches.planes[i];
    if (!m.ok) continue;
    problem_->AddResidualBlock(new PointToPlaneCost(plane_points[i], m.normal, m.offset), loss_.get(), block_);
    ++residuals_;
  }
}

RegistrationProblem::Solution RegistrationProblem::solve(int max_iterations, int threads) {
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  options.max_num_iterations = max_iterations;
  options.num_threads = std::max(1, threads);
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(options, problem_.get(), &summary);
  Solution s;
  s.usable = summary.IsSolutionUsable();
  s.iterations = static_cast<int>(summary.iterations.size());
  s.final_cost = summary.final_cost;
  s.message = summary.message;
  return s;
}

int RegistrationProblem::countInliers(double inlier_distance) const {
  if (!matches_) return 0;
  int inliers = 0;
  const double inlier_sq = inlier_distance * inlier_distance;
  for (size_t i = 0; i < matches_->edges.size(); ++i) {
    const EdgeMatch& m = matches_->edges[i];
    if (!m.ok) continue;
    double r[3];
    PointToLineResidual((*edge_points_)[i], m.a, m.b)(block_, r);
    inliers += r[0] * r[0] + r[1] * r[1] + r[2] * r[2] < inlier_sq;
  }
  for (size_t i = 0; i < matches_->planes.size(); ++i) {
    const PlaneMatch& m = matches_->planes[i];
    if (!m.ok) continue;
    double r = 0;
    PointToPlaneResidual((*plane_points_)[i], m.normal, m.offset)(block_, &r);
    inliers += r * r < inlier_sq;
  }
  return inliers;
}

}  // namespace riw::slam::lidar
