#include <riw/slam/lidar/analytic_costs.hpp>
#include <riw/slam/lidar/cost_functors.hpp>
#include <riw/slam/lidar/deskew.hpp>
#include <riw/slam/lidar/registration.hpp>

#include <ceres/ceres.h>
#include <spdlog/spdlog.h>
#include <ceres/manifold.h>
#include <ceres/product_manifold.h>
#include <riw/core/timing.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cstdio>
#include <cmath>
#include <memory>

namespace riw::slam::lidar {
namespace {

constexpr int kMaxNeighbours = 16;

struct Covariance {
  Eigen::Vector3d mean;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;  // eigenvalues ascending
};

Covariance covarianceOf(const std::vector<Eigen::Vector3d>& points) {
  Covariance c;
  c.mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) c.mean += p;
  c.mean /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) cov += (p - c.mean) * (p - c.mean).transpose();
  c.eigen.computeDirect(cov / static_cast<double>(points.size()));
  return c;
}

struct EdgeMatch {
  bool ok = false;
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
};
struct PlaneMatch {
  bool ok = false;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0;
};

std::unique_ptr<ceres::LossFunction> makeLoss(const std::string& name, double scale) {
  if (name == "huber") return std::make_unique<ceres::HuberLoss>(scale);
  if (name == "cauchy") return std::make_unique<ceres::CauchyLoss>(scale);
  return nullptr;
}

/// The gate schedule: (gate in m, max rounds); the last stage is the fine one.
std::vector<std::pair<double, int>> gateSchedule(bool has_prior, const RegistrationConfig& c) {
  std::vector<std::pair<double, int>> stages;
  if (!has_prior)
    for (double gate : c.coarse_gates)
      if (gate > c.max_neighbour_dist) stages.emplace_back(gate, c.coarse_rounds_each);
  stages.emplace_back(c.max_neighbour_dist, c.max_iterations);
  return stages;
}

}  // namespace

LineFit fitLine(const std::vector<Eigen::Vector3d>& points, double eigen_ratio) {
  LineFit fit;
  if (points.size() < 2) return fit;
  const Covariance c = covarianceOf(points);
  const Eigen::Vector3d lambda = c.eigen.eigenvalues();
  if (!(lambda[2] > eigen_ratio * lambda[1])) return fit;
  const Eigen::Vector3d direction = c.eigen.eigenvectors().col(2);
  fit.a = c.mean + 0.1 * direction;
  fit.b = c.mean - 0.1 * direction;
  fit.ok = true;
  return fit;
}

PlaneFit fitPlane(const std::vector<Eigen::Vector3d>& points, double max_deviation, double min_spread) {
  PlaneFit fit;
  if (points.size() < 3) return fit;
  const Covariance c = covarianceOf(points);
  fit.normal = c.eigen.eigenvectors().col(0);
  fit.offset = -fit.normal.dot(c.mean);
  for (const auto& p : points)
    if (std::abs(fit.normal.dot(p) + fit.offset) > max_deviation) return fit;
  // Degenerate (collinear) neighbourhoods have no defined normal.
  const Eigen::Vector3d lambda = c.eigen.eigenvalues();
  if (!(lambda[1] > 1e-6) || !(lambda[1] > min_spread * lambda[2])) return fit;
  fit.ok = true;
  return fit;
}

RegistrationResult registerToMap(const FeatureSet& edges, const FeatureSet& planes, const LocalMap& map,
                                 const SE3& initial, bool has_prior, const DeskewModel& deskew,
                                 const RegistrationConfig& config) {
  RegistrationResult result;
  result.pose = initial;
  const int k = std::clamp(config.neighbours, 3, kMaxNeighbours);
  std::vector<Eigen::Vector3d> edge_points, plane_points;
  std::vector<EdgeMatch> edge_matches(edges.size());
  std::vector<PlaneMatch> plane_matches(planes.size());
  ceres::ProductManifold<ceres::EigenQuaternionManifold, ceres::EuclideanManifold<3>> manifold;

  auto deskewed = [&](const FeatureSet& set, std::vector<Eigen::Vector3d>& out) {
    if (deskew.enabled)
      deskewPoints(set.points, set.time, deskew.previous_pose.inverse() * result.pose, deskew.reference, out);
    else
      deskewPoints(set.points, set.time, SE3(), 0.0, out);
  };

  const auto stages = gateSchedule(has_prior, config);
  for (size_t stage = 0; stage < stages.size(); ++stage) {
    const auto [gate, rounds] = stages[stage];
    const bool fine = stage + 1 == stages.size();
    const float gate_sq = static_cast<float>(gate * gate);
    bool stage_converged = false;
    for (int round = 0; round < rounds; ++round) {
      ++result.iterations;
      deskewed(edges, edge_points);
      deskewed(planes, plane_points);
      const SE3 pose = result.pose;
      Stopwatch round_watch;

      // Association (parallel): line / plane fits to the k nearest map points.
      auto associate = [&](MapLayer layer, const std::vector<Eigen::Vector3d>& pts, auto&& fit_and_store) {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, pts.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
          Eigen::Vector3f found[kMaxNeighbours];
          std::vector<Eigen::Vector3d> neighbours(k);
          for (size_t i = r.begin(); i != r.end(); ++i) {
            const Eigen::Vector3d q = pose * pts[i];
            if (map.nearest(layer, q.cast<float>(), k, found, gate_sq) < k) {
              fit_and_store(i, nullptr);
              continue;
            }
            for (int j = 0; j < k; ++j) neighbours[j] = found[j].cast<double>();
            fit_and_store(i, &neighbours);
          }
        });
      };
      associate(MapLayer::Edges, edge_points, [&](size_t i, const std::vector<Eigen::Vector3d>* nb) {
        EdgeMatch m;
        if (nb) {
          const LineFit line = fitLine(*nb, config.line_eigen_ratio);
          m.ok = line.ok, m.a = line.a, m.b = line.b;
        }
        edge_matches[i] = m;
      });
      associate(MapLayer::Planes, plane_points, [&](size_t i, const std::vector<Eigen::Vector3d>* nb) {
        PlaneMatch m;
        if (nb) {
          const PlaneFit plane = fitPlane(*nb, config.plane_max_deviation, config.plane_min_spread);
          m.ok = plane.ok, m.normal = plane.normal, m.offset = plane.offset;
        }
        plane_matches[i] = m;
      });
      const double associate_ms = round_watch.elapsedMs();
      // Solve: one robustified residual per correspondence (Eqs. 2-3, analytic Jacobians), LM on
      // the manifold.
      double block[kPoseBlockSize];
      poseToBlock(pose, block);
      ceres::Problem::Options problem_options;
      problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
      problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
      problem_options.disable_all_safety_checks = true;
      ceres::Problem problem(problem_options);
      problem.AddParameterBlock(block, kPoseBlockSize, &manifold);
      const auto loss = makeLoss(config.loss, config.loss_scale * gate / config.max_neighbour_dist);
      int n_edges = 0, n_planes = 0;
      for (size_t i = 0; i < edge_matches.size(); ++i) {
        if (!edge_matches[i].ok) continue;
        auto* cost = new PointToLineCost(edge_points[i], edge_matches[i].a, edge_matches[i].b);
        problem.AddResidualBlock(cost, loss.get(), block);
        ++n_edges;
      }
      for (size_t i = 0; i < plane_matches.size(); ++i) {
        if (!plane_matches[i].ok) continue;
        auto* cost = new PointToPlaneCost(plane_points[i], plane_matches[i].normal, plane_matches[i].offset);
        problem.AddResidualBlock(cost, loss.get(), block);
        ++n_planes;
      }
      result.edge_matches = n_edges;
      result.plane_matches = n_planes;
      if (n_edges + n_planes < config.min_correspondences) {
        result.failure = "too few correspondences (" + std::to_string(n_edges + n_planes) + ")";
        return result;
      }
      const double build_ms = round_watch.elapsedMs() - associate_ms;
      ceres::Solver::Options options;
      options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
      options.max_num_iterations = config.solver_iterations;
      options.num_threads = std::max(1, config.num_threads);
      options.logging_type = ceres::SILENT;
      options.minimizer_progress_to_stdout = false;
      ceres::Solver::Summary summary;
      ceres::Solve(options, &problem, &summary);
      result.solver_iterations += static_cast<int>(summary.iterations.size());
      result.final_cost = summary.final_cost;
      if (!summary.IsSolutionUsable()) {
        result.failure = "solver failed: " + summary.message;
        return result;
      }
      const SE3 updated = blockToPose(block);
      // Inliers at the solution (used to compare registrations from different initial guesses).
      result.inliers = 0;
      const double inlier_sq = config.inlier_distance * config.inlier_distance;
      for (size_t i = 0; i < edge_matches.size(); ++i) {
        if (!edge_matches[i].ok) continue;
        double r[3];
        PointToLineResidual(edge_points[i], edge_matches[i].a, edge_matches[i].b)(block, r);
        result.inliers += r[0] * r[0] + r[1] * r[1] + r[2] * r[2] < inlier_sq;
      }
      for (size_t i = 0; i < plane_matches.size(); ++i) {
        if (!plane_matches[i].ok) continue;
        double r = 0;
        PointToPlaneResidual(plane_points[i], plane_matches[i].normal, plane_matches[i].offset)(block, &r);
        result.inliers += r * r < inlier_sq;
      }
      const SE3 step = pose.inverse() * updated;
      result.pose = updated;
      spdlog::trace("registration round {} gate {:.2f}: {} edge + {} plane matches, cost {:.4g}, LM {} its, step {:.4f} m {:.4f} deg; associate {:.1f} ms, build {:.1f} ms, solve {:.1f} ms",
                    result.iterations, gate, n_edges, n_planes, summary.final_cost, summary.iterations.size(),
                    step.translation().norm(), rotationAngle(step.rotation()) * 180.0 / M_PI, associate_ms, build_ms,
                    round_watch.elapsedMs() - associate_ms - build_ms);
      result.last_step_m = step.translation().norm();
      result.last_step_deg = rotationAngle(step.rotation()) * 180.0 / M_PI;
      const bool small = result.last_step_m < config.converge_translation &&
                         result.last_step_deg < config.converge_rotation_deg;
      if (small) {
        stage_converged = true;
        break;
      }
    }
    if (fine) {
      result.converged = stage_converged;
      result.usable = stage_converged || (result.last_step_m < config.usable_factor * config.converge_translation &&
                                          result.last_step_deg < config.usable_factor * config.converge_rotation_deg);
      if (!stage_converged) {
        char buf[128];
        std::snprintf(buf, sizeof buf, "no convergence in %d rounds, last step %.3f m %.3f deg", rounds,
                      result.last_step_m, result.last_step_deg);
        result.failure = buf;
      }
    }
  }
  return result;
}

}  // namespace riw::slam::lidar
