#include <riw/core/timing.hpp>
#include <riw/slam/lidar/correspondences.hpp>
#include <riw/slam/lidar/deskew.hpp>
#include <riw/slam/lidar/registration.hpp>
#include <riw/slam/lidar/registration_problem.hpp>

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>

namespace riw::slam::lidar {
namespace {

/// The gate schedule: (gate in m, max rounds); the last stage is the fine one.
std::vector<std::pair<double, int>> gateSchedule(bool has_prior, const RegistrationConfig& c) {
  std::vector<std::pair<double, int>> stages;
  if (!has_prior)
    for (double gate : c.coarse_gates)
      if (gate > c.max_neighbour_dist) stages.emplace_back(gate, c.coarse_rounds_each);
  stages.emplace_back(c.max_neighbour_dist, c.max_iterations);
  return stages;
}

double degrees(const SE3& step) { return rotationAngle(step.rotation()) * 180.0 / M_PI; }

}  // namespace

RegistrationResult registerToMap(const FeatureSet& edges, const FeatureSet& planes, const LocalMap& map,
                                 const SE3& initial, bool has_prior, const DeskewModel& deskew,
                                 const RegistrationConfig& config) {
  RegistrationResult result;
  result.pose = initial;
  std::vector<Eigen::Vector3d> edge_points, plane_points;
  auto deskewed = [&](const FeatureSet& set, std::vector<Eigen::Vector3d>& out) {
    if (deskew.enabled)
      deskewPoints(set.points, set.time, deskew.previous_pose.inverse() * result.pose, deskew.reference, out);
    else
      deskewPoints(set.points, set.time, SE3(), 0.0, out);
  };

  const auto stages = gateSchedule(has_prior, config);
  for (size_t stage = 0; stage < stages.size(); ++stage) {
    const auto [gate, rounds] = stages[stage];
    bool stage_converged = false;
    for (int round = 0; round < rounds; ++round) {
      ++result.iterations;
      deskewed(edges, edge_points);
      deskewed(planes, plane_points);
      const SE3 pose = result.pose;
      Stopwatch round_watch;
      const Correspondences matches = associate(edge_points, plane_points, pose, map, gate, config);
      const double associate_ms = round_watch.elapsedMs();
      // The robust loss narrows with the gate: coarse rounds tolerate larger residuals.
      RegistrationProblem problem(pose, config.loss, config.loss_scale * gate / config.max_neighbour_dist);
      problem.addResiduals(edge_points, plane_points, matches);
      result.edge_matches = matches.numEdges();
      result.plane_matches = matches.numPlanes();
      if (problem.numResiduals() < config.min_correspondences) {
        result.failure = "too few correspondences (" + std::to_string(problem.numResiduals()) + ")";
        return result;
      }
      const double build_ms = round_watch.elapsedMs() - associate_ms;
      const RegistrationProblem::Solution solution = problem.solve(config.solver_iterations, config.num_threads);
      result.solver_iterations += solution.iterations;
      result.final_cost = solution.final_cost;
      if (!solution.usable) {
        result.failure = "solver failed: " + solution.message;
        return result;
      }
      result.inliers = problem.countInliers(config.inlier_distance);
      const SE3 step = pose.inverse() * problem.pose();
      result.pose = problem.pose();
      result.last_step_m = step.translation().norm();
      result.last_step_deg = degrees(step);
      spdlog::trace("registration round {} gate {:.2f}: {} edge + {} plane matches, cost {:.4g}, LM {} its, step {:.4f} m "
                    "{:.4f} deg; associate {:.1f} ms, build {:.1f} ms, solve {:.1f} ms",
                    result.iterations, gate, result.edge_matches, result.plane_matches, solution.final_cost,
                    solution.iterations, result.last_step_m, result.last_step_deg, associate_ms, build_ms,
                    round_watch.elapsedMs() - associate_ms - build_ms);
      if (result.last_step_m < config.converge_translation && result.last_step_deg < config.converge_rotation_deg) {
        stage_converged = true;
        break;
      }
    }
    if (stage + 1 == stages.size()) {  // the fine stage decides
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
