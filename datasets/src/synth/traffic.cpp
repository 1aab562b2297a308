// Ego trajectory and traffic: parked cars on the parking strips, moving cars following lanes
// (lead car, same direction, oncoming, crossing at intersections, jam platoons). All motions
// are sampled on one time grid; candidates that would overlap another car (or the ego) at
// any time of the sequence are rejected.
#include <algorithm>
#include <cmath>
#include <optional>

#include "world.hpp"

namespace riw::synth {
namespace {

constexpr double kCarHalfLength = 2.55, kCarHalfWidth = 1.05;

struct Footprint {
  double x, y, yaw;
};

bool obbOverlap(const Footprint& a, const Footprint& b) {
  const Eigen::Vector2d d(b.x - a.x, b.y - a.y);
  if (d.squaredNorm() > 40.0) return false;
  const Eigen::Vector2d axes[4] = {{std::cos(a.yaw), std::sin(a.yaw)}, {-std::sin(a.yaw), std::cos(a.yaw)},
                                   {std::cos(b.yaw), std::sin(b.yaw)}, {-std::sin(b.yaw), std::cos(b.yaw)}};
  auto radius = [&](const Eigen::Vector2d& ax, double yaw) {
    const Eigen::Vector2d u(std::cos(yaw), std::sin(yaw)), v(-std::sin(yaw), std::cos(yaw));
    return kCarHalfLength * std::abs(ax.dot(u)) + kCarHalfWidth * std::abs(ax.dot(v));
  };
  for (const auto& ax : axes)
    if (std::abs(d.dot(ax)) > radius(ax, a.yaw) + radius(ax, b.yaw)) return false;
  return true;
}

class TrafficPlanner {
 public:
  explicit TrafficPlanner(WorldContext& w) : w_(w) {
    const double T = static_cast<double>(w.config.frames - 1) / w.config.frame_rate;
    for (size_t i = w.t0_index; i < w.times.size() && w.times[i] <= T + 1e-9; i += 5) check_idx_.push_back(i);
    if (check_idx_.empty()) check_idx_.push_back(w.t0_index);
  }

  std::vector<Footprint> footprints(const LaneMotion& m) const {
    std::vector<Footprint> f;
    f.reserve(check_idx_.size());
    for (size_t i : check_idx_) {
      const SE3 p = w_.lanePose(m.road, m.s[i], m.lateral, m.forward);
      const Eigen::Vector3d e = p.rotation().col(0);
      f.push_back({p.translation().x(), p.translation().y(), std::atan2(e.y(), e.x())});
    }
    return f;
  }
  bool fits(const std::vector<Footprint>& f) const {
    for (const auto& other : moving_)
      for (size_t k = 0; k < f.size(); ++k)
        if (obbOverlap(f[k], other[k])) return false;
    for (const auto& p : parked_)
      for (const auto& q : f)
        if (obbOverlap(q, p)) return false;
    return true;
  }
  bool fitsParked(const Footprint& p) const {
    for (const auto& q : parked_)
      if (obbOverlap(p, q)) return false;
    for (const auto& other : moving_)
      for (const auto& q : other)
        if (obbOverlap(p, q)) return false;
    return true;
  }
  void acceptMoving(std::vector<Footprint> f) { moving_.push_back(std::move(f)); }
  void acceptParked(const Footprint& p) { parked_.push_back(p); }

 private:
  WorldContext& w_;
  std::vector<size_t> check_idx_;
  std::vector<std::vector<Footprint>> moving_;
  std::vector<Footprint> parked_;
};

/// Ego speed profile: scenario target speed, limited by lateral acceleration in curves and by
/// longitudinal acceleration, low-pass filtered so that the acceleration is smooth.
void simulateEgo(WorldContext& w) {
  const Road& road = w.roads[static_cast<size_t>(w.ego.road)];
  const bool jam = w.config.scenario == Scenario::kJam, highway = w.config.scenario == Scenario::kHighway;
  const double a_lat = highway ? 1.5 : 2.0;
  const double phase = w.rng.uniform(0, 6.28);
  auto target = [&](double t) {
    if (jam) return w.cruise * (1.0 - 0.8 * std::cos(2 * M_PI * t / 16.0 + phase));
    if (highway) return w.cruise * (1.0 + 0.05 * std::sin(2 * M_PI * t / 40.0 + phase));
    return w.cruise * (1.0 + 0.12 * std::sin(2 * M_PI * t / 27.0 + phase));
  };
  auto curveLimit = [&](double s, double v) {
    double lim = 1e9;
    const double horizon = std::max(20.0, 4.0 * v);
    for (double ds = 0; ds <= horizon; ds += 2.0) {
      const double k = std::abs(road.path.at(s + ds).curvature);
      if (k > 1e-6) lim = std::min(lim, std::sqrt(a_lat / k) + 0.15 * ds);  // brake ahead
    }
    return lim;
  };
  const double sim_dt = 0.01;
  const int sub = static_cast<int>(std::lround(w.dt / sim_dt));
  double s = 0, v = target(w.times.front()), a = 0;
  w.ego.s.assign(w.times.size(), 0.0);
  for (size_t i = 0; i < w.times.size(); ++i) {
    w.ego.s[i] = s;
    for (int k = 0; k < sub; ++k) {
      const double t = w.times[i] + k * sim_dt;
      const double goal = std::min(target(t), curveLimit(s, v));
      const double a_cmd = std::clamp((goal - v) / 1.2, -2.5, 1.2);
      a += (a_cmd - a) * sim_dt / 0.5;
      v = std::max(0.0, v + a * sim_dt);
      s += v * sim_dt;
    }
  }
  // Place the ego so that it is at the chosen start at t = 0.
  const double start = highway ? 300.0 : road.path.length() - 40.0;
  const double shift = start - w.ego.s[w.t0_index];
  for (double& x : w.ego.s) x += shift;
}

/// s(t) of a car at nominal speed v with a gentle periodic speed variation.
std::vector<double> cruiseProfile(const WorldContext& w, double s_ref, double t_ref, double v, bool forward, Rng& rng) {
  const double amp = rng.uniform(0.0, 0.08), P = rng.uniform(15, 40), phi = rng.uniform(0, 6.28);
  auto dist = [&](double t) {  // integral of v (1 + amp sin(2 pi t / P + phi)) dt from 0
    return v * t - v * amp * P / (2 * M_PI) * (std::cos(2 * M_PI * t / P + phi) - std::cos(phi));
  };
  std::vector<double> s(w.times.size());
  const double sign = forward ? 1.0 : -1.0;
  for (size_t i = 0; i < s.size(); ++i) s[i] = s_ref + sign * (dist(w.times[i]) - dist(t_ref));
  return s;
}

/// A follower of the ego (positive delay: ahead of it, negative: behind): s(t) = s_ego(t +
/// delay) + offset, the ego's own motion shifted in time, so gaps never close below `offset`.
std::vector<double> followProfile(const WorldContext& w, double delay, double offset) {
  std::vector<double> s(w.times.size());
  for (size_t i = 0; i < s.size(); ++i) s[i] = w.sAt(w.ego, w.times[i] + delay) + offset;
  return s;
}

/// Times in [0, T] at which the ego reaches the middle of each crossing of its road, with the
/// crossing road's index and arc length there.
struct EgoCrossing {
  double t;
  int road;
  double s_other;
};
std::vector<EgoCrossing> egoCrossings(const WorldContext& w) {
  std::vector<EgoCrossing> out;
  const Road& er = w.roads[static_cast<size_t>(w.ego.road)];
  const double T = w.times.back() - 25.0;
  for (const auto& c : er.crossings) {
    const double mid = 0.5 * (c.x() + c.y());
    const Eigen::Vector2d P = er.path.at(mid).p;
    int best = -1;
    double best_s = 0;
    for (size_t b = 0; b < w.roads.size(); ++b) {
      if (static_cast<int>(b) == w.ego.road) continue;
      double sb, lat;
      w.roads[b].path.project(P, sb, lat);
      if (std::abs(lat) < 2.0) best = static_cast<int>(b), best_s = sb;
    }
    if (best < 0) continue;
    for (size_t i = w.t0_index + 1; i < w.times.size() && w.times[i] <= T; ++i) {
      const double L = er.path.length();
      const double a = w.ego.s[i - 1] - mid, b = w.ego.s[i] - mid;
      // Detect passing mid (modulo the loop length).
      const double fa = std::floor(a / L), fb = std::floor(b / L);
      if (fb > fa) out.push_back({w.times[i], best, best_s});
    }
  }
  std::sort(out.begin(), out.end(), [](const EgoCrossing& a, const EgoCrossing& b) { return a.t < b.t; });
  return out;
}

/// Car models per body type and paint finish (distinct proportions each).
constexpr int kCarShapesPerFinish = 3;

/// WorldContext::car_meshes index of (body type, finish, shape).
size_t carMeshIndex(CarBody body, bool metallic, int shape) {
  return (static_cast<size_t>(body) * 2 + (metallic ? 1 : 0)) * kCarShapesPerFinish + static_cast<size_t>(shape);
}

/// The shared car models: every body type in both paint finishes (car_models.hpp).
void buildCarModels(WorldContext& w) {
  for (int b = 0; b < kCarModelCount; ++b)
    for (int finish = 0; finish < 2; ++finish) {
      CarMaterials m = w.mat.car;
      if (finish == 1) m.paint = w.mat.car_paint_metallic;
      for (int k = 0; k < kCarShapesPerFinish; ++k) {
        const int variant = finish * kCarShapesPerFinish + k;  // also alternates the van / truck styles
        const uint64_t seed = hash3(w.config.seed, 0xCA7ull, static_cast<uint64_t>(b * 16 + variant));
        w.car_meshes.push_back(w.addMesh(makeCarModel(static_cast<CarBody>(b), variant, seed, m)));
      }
    }
}

SceneObject makeCar(WorldContext& w, uint16_t cls, const std::string& role) {
  SceneObject o;
  o.instance_id = w.next_instance++;
  o.semantic_class = cls;
  // Two draws of the scene's sequence, as many as before: the model, then the paint.
  const uint64_t model_seed = w.rng.next(), paint_seed = w.rng.next();
  const CarPaint paint = sampleCarPaint(paint_seed);
  const int shape = static_cast<int>(hashCombine(model_seed, 0x5A4Eull) % kCarShapesPerFinish);
  o.mesh = w.car_meshes[carMeshIndex(sampleCarBody(model_seed), paint.metallic, shape)];
  o.tint = paint.albedo;
  o.role = role;
  return o;
}

}  // namespace

void buildTraffic(WorldContext& w) {
  // Shared car models; parked and moving cars draw models and paints from the same distributions.
  buildCarModels(w);
  // Time grid: 30 s of margin on both sides (followers look into the ego's past and future).
  const double T = static_cast<double>(w.config.frames - 1) / w.config.frame_rate;
  const double margin = 30.0;
  const int n_before = static_cast<int>(std::lround(margin / w.dt));
  const int n_total = n_before + static_cast<int>(std::ceil((T + margin) / w.dt)) + 1;
  for (int i = 0; i < n_total; ++i) w.times.push_back((i - n_before) * w.dt);
  w.t0_index = static_cast<size_t>(n_before);

  const bool highway = w.config.scenario == Scenario::kHighway, jam = w.config.scenario == Scenario::kJam;
  const Road& er = w.roads[0];
  w.ego.road = 0;
  w.ego.forward = true;
  const int ego_lane = highway ? 1 : (jam ? 1 : 0);
  w.ego.lateral = er.laneOffset(ego_lane, true);
  simulateEgo(w);

  // Scene trajectories cover [0, T + 0.5] at the grid resolution.
  auto toTrajectory = [&](const LaneMotion& m) {
    Trajectory tr;
    for (size_t i = w.t0_index; i < w.times.size() && w.times[i] <= T + 0.5 + 1e-9; ++i) {
      tr.times.push_back(w.times[i]);
      tr.poses.push_back(w.lanePose(m.road, m.s[i], m.lateral, m.forward));
      const double ds = i + 1 < m.s.size() ? m.s[i + 1] - m.s[i] : m.s[i] - m.s[i - 1];
      tr.speeds.push_back(std::abs(ds) / w.dt);
    }
    return tr;
  };
  w.scene.ego = toTrajectory(w.ego);

  TrafficPlanner planner(w);
  planner.acceptMoving(planner.footprints(w.ego));

  // Parked cars along the parking strips.
  std::vector<size_t> parkable;
  for (size_t r = 0; r < w.roads.size(); ++r)
    if (w.roads[r].parking_width >= 2.0) parkable.push_back(r);
  int parked = 0;
  for (int attempt = 0; attempt < w.parked_target * 20 && parked < w.parked_target && !parkable.empty(); ++attempt) {
    const size_t r = parkable[static_cast<size_t>(w.rng.uniformInt(0, static_cast<int>(parkable.size()) - 1))];
    const Road& road = w.roads[r];
    const double s = w.rng.uniform(0, road.path.length());
    if (road.inCrossing(s, 6.0)) continue;
    const bool right = w.rng.chance(0.5);
    const double lateral = (right ? -1.0 : 1.0) * (road.lanes * road.lane_width + road.parking_width * 0.5 + w.rng.uniform(-0.1, 0.1));
    const SE3 pose = w.lanePose(static_cast<int>(r), s, lateral, right);
    const Eigen::Vector3d e = pose.rotation().col(0);
    const Footprint fp{pose.translation().x(), pose.translation().y(), std::atan2(e.y(), e.x())};
    if (!planner.fitsParked(fp)) continue;
    planner.acceptParked(fp);
    SceneObject o = makeCar(w, cls::kCar, "parked");
    o.pose = pose;
    w.scene.objects.push_back(std::move(o));
    ++parked;
  }

  // Moving cars by role.
  const std::vector<EgoCrossing> crossings = egoCrossings(w);
  size_t next_crossing = 0;
  int jam_ahead = 0, jam_behind = 0, jam_side_ahead = 0, jam_side_behind = 0;
  auto propose = [&](const std::string& role, Rng& rng) -> std::optional<LaneMotion> {
    LaneMotion m;
    m.road = 0;
    const double s_ego0 = w.ego.s[w.t0_index];
    if (role == "lead") {
      m.lateral = w.ego.lateral;
      m.s = jam ? followProfile(w, 1.0, 7.5) : followProfile(w, rng.uniform(1.2, 2.0), rng.uniform(8, 12));
      return m;
    }
    if (role == "jam") {  // platoons in the ego lane and the lane beside it
      const int slot = rng.uniformInt(0, 3);
      const bool side = slot >= 2, ahead = slot % 2 == 0;
      int& count = side ? (ahead ? jam_side_ahead : jam_side_behind) : (ahead ? jam_ahead : jam_behind);
      const int k = count + (side || !ahead ? 1 : 2);  // k = 1 in the ego lane is the lead car
      m.lateral = side ? er.laneOffset(0, true) : w.ego.lateral;
      const double delay = (ahead ? 1.0 : -1.0) * (k * 1.0 + (side ? rng.uniform(-0.4, 0.4) : 0.0));
      m.s = followProfile(w, delay, (ahead ? 1.0 : -1.0) * k * 7.5 + (side ? rng.uniform(-3, 3) : 0.0));
      ++count;
      return m;
    }
    if (role == "behind") {
      m.lateral = w.ego.lateral;
      m.s = followProfile(w, -rng.uniform(1.5, 3.0), -rng.uniform(8, 14));
      return m;
    }
    if (role == "same-direction") {
      const int lane = highway ? rng.uniformInt(0, er.lanes - 1) : (jam ? 0 : 0);
      m.lateral = er.laneOffset(lane, true);
      const double v = highway ? w.cruise + (ego_lane - lane) * 3.0 + rng.uniform(-1.5, 1.5) : w.cruise * rng.uniform(1.15, 1.45);
      const double s0 = highway ? s_ego0 + rng.uniform(-60, 250) : s_ego0 + rng.uniform(40, 200);
      m.s = cruiseProfile(w, s0, 0.0, v, true, rng);
      return m;
    }
    if (role == "oncoming") {
      const int lane = rng.uniformInt(0, er.lanes - 1);
      m.lateral = er.laneOffset(lane, false);
      m.forward = false;
      const double v = highway ? rng.uniform(20, 30) : rng.uniform(0.7, 1.3) * std::max(w.cruise, 8.0);
      const double Tseq = static_cast<double>(w.config.frames - 1) / w.config.frame_rate;
      const double t_meet = rng.uniform(0.3, std::max(0.5, Tseq + 2.0));
      m.s = cruiseProfile(w, w.sAt(w.ego, t_meet), t_meet, v, false, rng);
      return m;
    }
    if (role == "crossing" && !crossings.empty()) {
      const EgoCrossing& c = crossings[next_crossing++ % crossings.size()];
      const Road& cr = w.roads[static_cast<size_t>(c.road)];
      m.road = c.road;
      m.forward = rng.chance(0.5);
      m.lateral = cr.laneOffset(rng.uniformInt(0, cr.lanes - 1), m.forward);
      const double v = rng.uniform(6, 12);
      m.s = cruiseProfile(w, c.s_other, c.t - rng.uniform(1.5, 5.0), v, m.forward, rng);
      return m;
    }
    // Anywhere on the network.
    m.road = rng.uniformInt(0, static_cast<int>(w.roads.size()) - 1);
    const Road& rr = w.roads[static_cast<size_t>(m.road)];
    m.forward = rng.chance(0.5);
    m.lateral = rr.laneOffset(rng.uniformInt(0, rr.lanes - 1), m.forward);
    m.s = cruiseProfile(w, rng.uniform(0, rr.path.length()), 0.0, highway ? rng.uniform(18, 30) : rng.uniform(6, 13),
                        m.forward, rng);
    return m;
  };
  std::vector<std::string> cycle;
  if (jam) cycle = {"jam", "jam", "oncoming", "jam", "jam", "oncoming", "crossing"};
  else if (highway) cycle = {"same-direction", "same-direction", "oncoming", "same-direction", "oncoming", "behind", "oncoming"};
  else cycle = {"oncoming", "crossing", "same-direction", "oncoming", "crossing", "behind", "oncoming", "same-direction", "crossing", "other"};
  int placed = 0;
  for (int i = 0; placed < w.moving_target && i < w.moving_target * 8; ++i) {
    const std::string role = placed == 0 ? "lead" : cycle[static_cast<size_t>(i - 1) % cycle.size()];
    Rng rng(hash3(w.config.seed, 0x7AFF1Cull, static_cast<uint64_t>(i)));
    for (int attempt = 0; attempt < 12; ++attempt) {
      std::optional<LaneMotion> m = propose(role, rng);
      if (!m) break;
      std::vector<Footprint> f = planner.footprints(*m);
      if (!planner.fits(f)) {
        if (role == "jam" || role == "lead") break;
        continue;
      }
      planner.acceptMoving(std::move(f));
      SceneObject o = makeCar(w, cls::kMovingCar, role == "other" ? "same-network" : role);
      o.moving = true;
      o.trajectory = toTrajectory(*m);
      w.scene.objects.push_back(std::move(o));
      ++placed;
      break;
    }
  }
}

}  // namespace riw::synth
