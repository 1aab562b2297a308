#include <riw/slam/lidar/deskew.hpp>
#include <riw/slam/lidar/lidar_odometry.hpp>
#include <riw/slam/lidar/voxel_filter.hpp>

#include <riw/core/timing.hpp>

#include <spdlog/spdlog.h>

#include <cmath>
#include <optional>
#include <tuple>

namespace riw::slam::lidar {
namespace {

FeatureSet voxelFilter(const FeatureSet& in, double voxel) {
  FeatureSet out;
  for (uint32_t i : voxelDownsampleIndices(in.points, voxel)) out.push(in.points[i], in.time[i]);
  return out;
}

/// Features moved to the reference time with `motion` and into the world with `pose`.
std::vector<Eigen::Vector3f> toWorld(const FeatureSet& set, const SE3& pose, const SE3& motion, double reference,
                                     bool deskew) {
  std::vector<Eigen::Vector3d> local;
  deskewPoints(set.points, set.time, deskew ? motion : SE3(), reference, local);
  std::vector<Eigen::Vector3f> world(local.size());
  for (size_t i = 0; i < local.size(); ++i) world[i] = (pose * local[i]).cast<float>();
  return world;
}

}  // namespace

struct LidarOdometry::Impl {
  explicit Impl(const LidarOdometryConfig& c) : config(c), map(c.map) {}

  LidarOdometryConfig config;
  LocalMap map;
  std::vector<SE3> poses;
  SE3 velocity;  // T_{k-1}^-1 T_k of the last registered frame
  bool has_velocity = false;
  SE3 last_keyframe;
  // The first map frame is inserted before any motion is known; it is kept to be deskewed
  // and re-inserted once the first registration gives the velocity.
  bool bootstrap_pending = false;
  FeatureSet first_edges, first_planes;

  SE3 predict() const {
    if (poses.empty()) return SE3();
    return has_velocity ? poses.back() * velocity : poses.back();
  }

  void insertKeyframe(const FeatureSet& edges, const FeatureSet& planes, const SE3& pose, const SE3& motion) {
    const double ref = config.sweep.reference;
    map.insert(toWorld(edges, pose, motion, ref, config.deskew), toWorld(planes, pose, motion, ref, config.deskew),
               pose.translation());
    last_keyframe = pose;
  }

  bool isKeyframe(const SE3& pose) const {
    const SE3 moved = last_keyframe.inverse() * pose;
    return moved.translation().norm() >= config.keyframe_distance ||
           rotationAngle(moved.rotation()) * 180.0 / M_PI >= config.keyframe_angle_deg;
  }

  /// Registration from several starts: each runs two rounds (with the coarse-to-fine gates when
  /// there is no prior), the one with the most inliers is refined to convergence. Returns the
  /// winner's index too.
  std::pair<RegistrationResult, size_t> registerFromStarts(const FeatureSet& edges, const FeatureSet& planes,
                                                          const std::vector<SE3>& starts, bool has_prior,
                                                          const DeskewModel& deskew) const {
    RegistrationConfig trial = config.registration;
    trial.max_iterations = std::min(trial.max_iterations, 2);
    RegistrationResult best;
    size_t winner = 0;
    int rounds = 0;
    for (size_t h = 0; h < starts.size(); ++h) {
      RegistrationResult reg = registerToMap(edges, planes, map, starts[h], has_prior, deskew, trial);
      rounds += reg.iterations;
      spdlog::debug("start {}: at ({:.3f}, {:.3f}, {:.3f}), {} inliers of {} matches", h, reg.pose.translation().x(),
                    reg.pose.translation().y(), reg.pose.translation().z(), reg.inliers,
                    reg.edge_matches + reg.plane_matches);
      if (h == 0 || reg.inliers > best.inliers) best = reg, winner = h;
    }
    RegistrationResult refined = registerToMap(edges, planes, map, best.pose, true, deskew, config.registration);
    refined.iterations += rounds;
    return {refined, winner};
  }

  /// Without a motion prior: the forward-motion hypotheses of the config.
  RegistrationResult registerWithoutPrior(const FeatureSet& edges, const FeatureSet& planes, const SE3& from,
                                          const DeskewModel& deskew) const {
    std::vector<SE3> starts;
    for (double m : config.initial_forward_motions)
      starts.push_back(from * SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(m, 0, 0)));
    if (starts.empty()) starts.push_back(from);
    return registerFromStarts(edges, planes, starts, false, deskew).first;
  }

  /// guess/previous_frame set: the initial guess comes from outside (visual odometry on the
  /// pipeline's keyframes) and the sweep motion for deskewing from the frame before.
  LidarFrameResult process(const PointCloud& scan, const std::optional<SE3>& guess = std::nullopt,
                           const std::optional<SE3>& previous_frame = std::nullopt,
                           const std::vector<SE3>& alternatives = {}) {
    LidarFrameResult r;
    r.index = poses.size();
    r.prediction = guess ? *guess : predict();
    r.input_points = scan.size();
    if (scan.dynamic.size() == scan.size())
      for (uint8_t d : scan.dynamic) r.dynamic_points += d ? 1 : 0;
    Stopwatch total, watch;
    auto stage = [&](const char* name) {
      r.timings_ms.emplace_back(name, watch.elapsedMs());
      watch.reset();
    };

    const std::vector<Eigen::Vector3f> points = filterPoints(scan, config.preprocess);
    r.kept_points = points.size();
    if (points.size() < config.min_points) {
      stage("preprocess");
      r.pose = r.prediction;
      r.warning = "near-empty scan (" + std::to_string(points.size()) + " usable points): using the prediction";
      poses.push_back(r.pose);
      r.timings_ms.emplace_back("total", total.elapsedMs());
      return r;
    }
    const RingScan rings = buildRingScan(points, config.rings, config.sweep);
    stage("preprocess");
    const LoamFeatures features = extractFeatures(rings, config.features);
    stage("features");
    const FeatureSet edges = voxelFilter(features.less_sharp, config.edge_voxel);
    const FeatureSet planes = voxelFilter(features.less_flat, config.plane_voxel);
    r.edges = edges.size();
    r.planes = planes.size();
    stage("downsample");

    if (map.empty()) {
      // First usable frame: it defines (or re-seeds) the map.
      r.pose = r.prediction;
      r.converged = true;
      stage("registration");
      if (previous_frame) {
        velocity = previous_frame->inverse() * r.pose;
        has_velocity = true;
      }
      insertKeyframe(features.less_sharp, features.less_flat, r.pose, has_velocity ? velocity : SE3());
      r.keyframe = true;
      bootstrap_pending = !has_velocity && config.deskew;
      if (bootstrap_pending) {
        first_edges = features.less_sharp;
        first_planes = features.less_flat;
      }
      stage("map_update");
      poses.push_back(r.pose);
      r.timings_ms.emplace_back("total", total.elapsedMs());
      return r;
    }

    const SE3 previous = previous_frame ? *previous_frame : poses.back();
    const DeskewModel deskew{config.deskew, previous, config.sweep.reference};
    RegistrationResult reg;
    if (!alternatives.empty() && (has_velocity || guess)) {
      // Second opinions on the initial guess (the pipeline's LiDAR-only prediction when the
      // visual estimate disagrees with it): the start that registers best wins.
      std::vector<SE3> starts{r.prediction};
      starts.insert(starts.end(), alternatives.begin(), alternatives.end());
      size_t winner = 0;
      std::tie(reg, winner) = registerFromStarts(edges, planes, starts, true, deskew);
      r.used_alternative = winner > 0;
      r.prediction = starts[winner];
    } else {
      reg = has_velocity || guess ? registerToMap(edges, planes, map, r.prediction, true, deskew, config.registration)
                                  : registerWithoutPrior(edges, planes, r.prediction, deskew);
    }
    if (bootstrap_pending && reg.converged && config.deskew && !guess) {
      // The first motion is known now: deskew the first frame with it, re-seed the map, refine.
      const SE3 first_motion = poses.back().inverse() * reg.pose;
      map.clear();
      insertKeyframe(first_edges, first_planes, poses.back(), first_motion);
      const int rounds = reg.iterations;
      reg = registerToMap(edges, planes, map, reg.pose, true, deskew, config.registration);
      reg.iterations += rounds;
    }
    if (bootstrap_pending && reg.usable) {
      bootstrap_pending = false;
      first_edges = FeatureSet();
      first_planes = FeatureSet();
    }
    r.iterations = reg.iterations;
    r.solver_iterations = reg.solver_iterations;
    r.edge_matches = reg.edge_matches;
    r.plane_matches = reg.plane_matches;
    r.inliers = reg.inliers;
    r.converged = reg.converged;
    if (reg.usable) {
      r.pose = reg.pose;
      velocity = poses.back().inverse() * r.pose;
      has_velocity = true;
      if (!reg.converged) r.warning = "registration converged slowly (" + reg.failure + "): using its result";
    } else {
      r.pose = r.prediction;
      r.warning = "registration did not converge (" + reg.failure + "): using the prediction";
    }
    stage("registration");

    if (reg.usable && isKeyframe(r.pose)) {
      insertKeyframe(features.less_sharp, features.less_flat, r.pose, velocity);
      r.keyframe = true;
    }
    stage("map_update");
    poses.push_back(r.pose);
    r.timings_ms.emplace_back("total", total.elapsedMs());
    return r;
  }

  LidarFrameResult skipFrame(const std::string& reason) {
    LidarFrameResult r;
    r.index = poses.size();
    r.prediction = predict();
    r.pose = r.prediction;
    r.skipped = true;
    r.warning = reason + ": using the constant-velocity prediction";
    poses.push_back(r.pose);
    return r;
  }
};

LidarOdometry::LidarOdometry(const LidarOdometryConfig& config) : impl_(std::make_unique<Impl>(config)) {}
LidarOdometry::~LidarOdometry() = default;
LidarOdometry::LidarOdometry(LidarOdometry&&) noexcept = default;
LidarOdometry& LidarOdometry::operator=(LidarOdometry&&) noexcept = default;

LidarFrameResult LidarOdometry::process(const PointCloud& scan) { return impl_->process(scan); }
LidarFrameResult LidarOdometry::process(const PointCloud& scan, const SE3& guess, const SE3& previous_frame_pose,
                                        const std::vector<SE3>& alternatives) {
  return impl_->process(scan, guess, previous_frame_pose, alternatives);
}
LidarFrameResult LidarOdometry::skipFrame(const std::string& reason) { return impl_->skipFrame(reason); }
const std::vector<SE3>& LidarOdometry::poses() const { return impl_->poses; }
const LidarOdometryConfig& LidarOdometry::config() const { return impl_->config; }
const LocalMap& LidarOdometry::map() const { return impl_->map; }

LidarOdometryConfig LidarOdometryConfig::fromConfig(ConfigReader reader) {
  LidarOdometryConfig c;
  reader.get("deskew", c.deskew)
      .get("edge_voxel", c.edge_voxel, 0.0, 10.0)
      .get("plane_voxel", c.plane_voxel, 0.0, 10.0)
      .get("keyframe_distance", c.keyframe_distance, 0.0, 100.0)
      .get("keyframe_angle_deg", c.keyframe_angle_deg, 0.0, 180.0)
      .get("min_points", c.min_points, size_t{0}, size_t{10000000})
      .get("initial_forward_motions", c.initial_forward_motions);
  reader.section("preprocess")
      .get("min_range", c.preprocess.min_range, 0.0, 1000.0)
      .get("max_range", c.preprocess.max_range, 0.0, 10000.0)
      .get("drop_dynamic", c.preprocess.drop_dynamic);
  reader.section("rings")
      .getChoice("mode", c.rings.mode, {"auto", "order", "elevation"})
      .get("num_rings", c.rings.num_rings, 1, 1024)
      .get("fov_up_deg", c.rings.fov_up_deg, -90.0, 90.0)
      .get("fov_down_deg", c.rings.fov_down_deg, -90.0, 90.0);
  reader.section("sweep")
      .get("direction", c.sweep.direction, -1, 1)
      .get("start_azimuth_deg", c.sweep.start_azimuth_deg, -360.0, 360.0)
      .get("reference", c.sweep.reference, 0.0, 1.0);
  reader.section("features")
      .get("neighbours", c.features.neighbours, 1, 20)
      .get("sectors", c.features.sectors, 1, 64)
      .get("max_sharp", c.features.max_sharp, 0, 1000)
      .get("max_less_sharp", c.features.max_less_sharp, 0, 1000)
      .get("max_flat", c.features.max_flat, 0, 1000)
      .get("edge_threshold", c.features.edge_threshold, 0.0, 1e6)
      .get("plane_threshold", c.features.plane_threshold, 0.0, 1e6)
      .get("suppress_sq_dist", c.features.suppress_sq_dist, 0.0, 100.0)
      .get("occlusion_sq_gap", c.features.occlusion_sq_gap, 0.0, 100.0)
      .get("occlusion_ratio", c.features.occlusion_ratio, 0.0, 10.0)
      .get("parallel_ratio", c.features.parallel_ratio, 0.0, 1.0)
      .get("less_flat_voxel", c.features.less_flat_voxel, 0.0, 10.0);
  ConfigReader reg = reader.section("registration");
  reg.get("max_iterations", c.registration.max_iterations, 1, 1000)
      .get("solver_iterations", c.registration.solver_iterations, 1, 1000)
      .get("neighbours", c.registration.neighbours, 3, 16)
      .get("max_neighbour_dist", c.registration.max_neighbour_dist, 0.01, 100.0)
      .get("line_eigen_ratio", c.registration.line_eigen_ratio, 1.0, 1e6)
      .get("plane_max_deviation", c.registration.plane_max_deviation, 0.0, 100.0)
      .get("plane_min_spread", c.registration.plane_min_spread, 0.0, 1.0)
      .getChoice("loss", c.registration.loss, {"huber", "cauchy", "none"})
      .get("loss_scale", c.registration.loss_scale, 1e-6, 100.0)
      .get("converge_translation", c.registration.converge_translation, 0.0, 10.0)
      .get("converge_rotation_deg", c.registration.converge_rotation_deg, 0.0, 10.0)
      .get("min_correspondences", c.registration.min_correspondences, 0, 1000000)
      .get("num_threads", c.registration.num_threads, 1, 256)
      .get("coarse_gates", c.registration.coarse_gates)
      .get("coarse_rounds_each", c.registration.coarse_rounds_each, 0, 100)
      .get("inlier_distance", c.registration.inlier_distance, 0.0, 10.0)
      .get("usable_factor", c.registration.usable_factor, 1.0, 1e6);
  ConfigReader map = reader.section("map");
  map.get("max_distance", c.map.max_distance, 1.0, 10000.0);
  for (auto [name, grid] : {std::pair<const char*, VoxelMapConfig*>{"edges", &c.map.edges}, {"planes", &c.map.planes}}) {
    map.section(name)
        .get("voxel_size", grid->voxel_size, 0.01, 100.0)
        .get("max_points_per_voxel", grid->max_points_per_voxel, 1, 10000)
        .get("min_point_spacing", grid->min_point_spacing, 0.0, 100.0);
  }
  return c;
}

}  // namespace riw::slam::lidar
