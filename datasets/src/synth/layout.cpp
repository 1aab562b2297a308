// Static world: road surfaces, lane markings, sidewalks and kerbs, highway barriers, terrain,
// buildings with textured facades, trees and poles.
#include <cmath>

#include "world.hpp"

namespace riw::synth {

template <typename F>
void OccupancyGrid::forRect(const Eigen::Vector2d& c, const Eigen::Vector2d& half, double yaw, F&& f) {
  const Eigen::Vector2d ax(std::cos(yaw), std::sin(yaw)), ay(-std::sin(yaw), std::cos(yaw));
  for (double u = -half.x(); u <= half.x() + 1e-9; u += 0.5)
    for (double v = -half.y(); v <= half.y() + 1e-9; v += 0.5)
      if (!f(Eigen::Vector2d(c + u * ax + v * ay))) return;
}

bool OccupancyGrid::rectFree(const Eigen::Vector2d& c, const Eigen::Vector2d& half, double yaw) const {
  bool ok = true;
  forRect(c, half, yaw, [&](const Eigen::Vector2d& p) { return ok = free(p); });
  return ok;
}

void OccupancyGrid::markRect(const Eigen::Vector2d& c, const Eigen::Vector2d& half, double yaw) {
  forRect(c, half, yaw, [&](const Eigen::Vector2d& p) {
    mark(p);
    return true;
  });
}

namespace {

/// Intervals of [0, L] outside the road's crossings (with a margin).
std::vector<Eigen::Vector2d> freeIntervals(const Road& r, double margin) {
  std::vector<Eigen::Vector2d> out;
  const double L = r.path.length();
  double start = 0;
  bool in_free = !r.inCrossing(0, margin);
  for (double s = 0.5; s <= L; s += 0.5) {
    const bool f = !r.inCrossing(s, margin);
    if (f && !in_free) start = s;
    if (!f && in_free) out.emplace_back(start, s);
    in_free = f;
  }
  if (in_free) out.emplace_back(start, L);
  return out;
}

void dashes(MeshBuilder& b, const RoadPath& path, double s0, double s1, double lateral, double width, double dash,
            double gap, uint16_t mat) {
  for (double s = s0; s + dash <= s1; s += dash + gap)
    b.ribbon(path, s, s + dash, lateral - width / 2, lateral + width / 2, 0.01f, 1.0, mat);
}

}  // namespace

void buildRoadGeometry(WorldContext& w) {
  Mesh road, marks, walk, barrier;
  road.name = "road";
  marks.name = "lane_markings";
  walk.name = "sidewalks";
  barrier.name = "barriers";
  MeshBuilder br(road), bm(marks), bw(walk), bb(barrier);
  for (const Road& r : w.roads) {
    const RoadPath& p = r.path;
    const double L = p.length(), chw = r.carriageHalfWidth();
    const double step = r.highway ? 4.0 : 1.0;
    br.ribbon(p, 0, L, -chw, chw, 0.0f, step, w.mat.asphalt);
    for (const auto& iv : freeIntervals(r, 1.0)) {
      const double s0 = iv.x(), s1 = iv.y();
      if (s1 - s0 < 2.0) continue;
      // Centre line (dashed in town, double solid on the motorway is the barrier), lane
      // dividers dashed, edge lines solid.
      if (!r.highway) dashes(bm, p, s0, s1, 0.0, 0.12, 3.0, 5.0, w.mat.marking);
      for (int k = 1; k < r.lanes; ++k)
        for (double sgn : {-1.0, 1.0}) dashes(bm, p, s0, s1, sgn * k * r.lane_width, 0.15, 3.0, 9.0, w.mat.marking);
      for (double sgn : {-1.0, 1.0}) {
        const double edge = sgn * (r.lanes * r.lane_width + 0.1);
        bm.ribbon(p, s0, s1, edge - 0.075, edge + 0.075, 0.01f, step, w.mat.marking);
      }
      if (r.sidewalk_width > 0) {
        const float kh = static_cast<float>(r.kerb_height);
        for (double sgn : {-1.0, 1.0}) {
          const double a = sgn * chw, b = sgn * (chw + r.sidewalk_width);
          bw.ribbon(p, s0, s1, std::min(a, b), std::max(a, b), kh, step, w.mat.sidewalk);
          bw.wall(p, s0, s1, a, 0.0f, kh, step, w.mat.kerb);
        }
      }
      if (r.highway) {
        // Median: concrete barrier 0.9 m high; outer guard rails on posts.
        bb.wall(p, s0, s1, -0.3, 0.0f, 0.9f, step, w.mat.barrier);
        bb.wall(p, s0, s1, 0.3, 0.0f, 0.9f, step, w.mat.barrier);
        bb.ribbon(p, s0, s1, -0.3, 0.3, 0.9f, step, w.mat.barrier);
        for (double sgn : {-1.0, 1.0}) {
          const double l = sgn * (chw + 0.6);
          bb.wall(p, s0, s1, l, 0.45f, 0.8f, step, w.mat.rail);
          for (double s = s0; s < s1; s += 4.0) {
            const Eigen::Vector2d q = p.at(s).offset(l + sgn * 0.08);
            bb.box({float(q.x()), float(q.y()), 0.4f}, {0.06f, 0.06f, 0.4f}, 0.0f, w.mat.rail);
          }
        }
      }
    }
    // Keep everything else off the road band.
    for (double s = 0; s <= L; s += 0.5) {
      const PathPoint pp = p.at(s);
      const double hw = r.totalHalfWidth() + (r.highway ? 2.0 : 0.5);
      for (double l = -hw; l <= hw; l += 0.5) w.grid.mark(pp.offset(l));
    }
  }
  w.addStatic(w.addMesh(std::move(road)), cls::kRoad);
  if (!marks.triangles.empty()) w.addStatic(w.addMesh(std::move(marks)), cls::kLaneMarking);
  if (!walk.triangles.empty()) w.addStatic(w.addMesh(std::move(walk)), cls::kSidewalk);
  if (!barrier.triangles.empty()) w.addStatic(w.addMesh(std::move(barrier)), cls::kFence);
  // Ground plane under everything (slightly below the road).
  Mesh ground;
  ground.name = "terrain";
  MeshBuilder bg(ground);
  Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
  for (const Road& r : w.roads)
    for (double s : r.path.samples(20.0)) {
      lo = lo.cwiseMin(r.path.at(s).p);
      hi = hi.cwiseMax(r.path.at(s).p);
    }
  lo.array() -= 400.0;
  hi.array() += 400.0;
  bg.quad({float(lo.x()), float(lo.y()), -0.02f}, {float(hi.x()), float(lo.y()), -0.02f},
          {float(hi.x()), float(hi.y()), -0.02f}, {float(lo.x()), float(hi.y()), -0.02f}, w.mat.terrain);
  w.addStatic(w.addMesh(std::move(ground)), cls::kTerrain);
}

namespace {

void addBuilding(WorldContext& w, const Eigen::Vector2d& c, double yaw, double width, double depth, double height) {
  Mesh m;
  m.name = "building";
  MeshBuilder b(m);
  const uint16_t facade = w.mat.facades[static_cast<size_t>(w.rng.uniformInt(0, static_cast<int>(w.mat.facades.size()) - 1))];
  const float hx = static_cast<float>(width / 2), hy = static_cast<float>(depth / 2), h = static_cast<float>(height);
  b.hexahedron({Eigen::Vector3f(-hx, -hy, 0), {hx, -hy, 0}, {hx, hy, 0}, {-hx, hy, 0}, {-hx, -hy, h}, {hx, -hy, h},
                {hx, hy, h}, {-hx, hy, h}},
               {w.mat.roof, w.mat.roof, facade, facade, facade, facade});
  const SE3 pose(Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())), Eigen::Vector3d(c.x(), c.y(), 0));
  w.addStatic(w.addMesh(std::move(m)), cls::kBuilding, pose);
}

}  // namespace

void buildDressing(WorldContext& w) {
  Mesh trunks, crowns, poles;
  trunks.name = "tree_trunks";
  crowns.name = "tree_crowns";
  poles.name = "poles";
  MeshBuilder bt(trunks), bc(crowns), bp(poles);
  const double density = w.config.building_density;
  auto tree = [&](const Eigen::Vector2d& q) {
    const float trunk_h = static_cast<float>(w.rng.uniform(2.2, 3.8)), trunk_r = static_cast<float>(w.rng.uniform(0.12, 0.25));
    bt.cylinder({float(q.x()), float(q.y()), -0.02f}, {0, 0, trunk_h + 0.5f}, trunk_r, 8, w.mat.bark);
    const float cr = static_cast<float>(w.rng.uniform(1.4, 2.8));
    bc.blob({float(q.x()), float(q.y()), trunk_h + cr * 0.8f}, {cr, cr, cr * 1.1f}, 2, 0.18f, w.rng, w.mat.foliage);
  };
  for (const Road& r : w.roads) {
    const RoadPath& p = r.path;
    const double edge = r.totalHalfWidth();
    for (double sgn : {-1.0, 1.0}) {
      if (!r.highway) {
        // Buildings along the street.
        double s = w.rng.uniform(0, 8);
        while (s < p.length()) {
          const double width = w.rng.uniform(8, 22), depth = w.rng.uniform(8, 16), height = w.rng.uniform(6, 24);
          const double setback = w.rng.uniform(0.5, 4.0);
          const PathPoint pp = p.at(s + width / 2);
          const Eigen::Vector2d c = pp.offset(sgn * (edge + setback + depth / 2));
          const Eigen::Vector2d half(width / 2 + 0.3, depth / 2 + 0.3);
          if (w.rng.uniform() < density && w.grid.rectFree(c, half, pp.heading)) {
            addBuilding(w, c, pp.heading, width, depth, height);
            w.grid.markRect(c, half, pp.heading);
          }
          s += width + (w.rng.chance(0.25) ? w.rng.uniform(6, 14) : w.rng.uniform(0.0, 3.0));
        }
        // Street trees on the sidewalk and lamp poles at the kerb.
        for (double st = w.rng.uniform(0, 10); st < p.length(); st += w.rng.uniform(12, 26)) {
          if (r.inCrossing(st, 4.0) || w.rng.uniform() > density) continue;
          const Eigen::Vector2d q = p.at(st).offset(sgn * (edge - 0.7));
          tree(q);
        }
        for (double sp = w.rng.uniform(0, 15); sp < p.length(); sp += w.rng.uniform(25, 40)) {
          if (r.inCrossing(sp, 3.0)) continue;
          const PathPoint pp = p.at(sp);
          const Eigen::Vector2d q = pp.offset(sgn * (r.carriageHalfWidth() + 0.4));
          bp.cylinder({float(q.x()), float(q.y()), 0.0f}, {0, 0, 7.0f}, 0.09f, 8, w.mat.pole);
          const Eigen::Vector2d arm = -sgn * pp.left();
          bp.cylinder({float(q.x()), float(q.y()), 6.9f}, {float(arm.x() * 1.8), float(arm.y() * 1.8), 0.0f}, 0.05f, 6,
                      w.mat.pole);
        }
      } else {
        // Motorway: clumps of trees and occasional far buildings beyond the guard rails.
        for (double st = w.rng.uniform(0, 20); st < p.length(); st += w.rng.uniform(8, 30)) {
          const Eigen::Vector2d q = p.at(st).offset(sgn * (edge + w.rng.uniform(6, 30)));
          if (w.grid.free(q) && w.rng.uniform() < density) tree(q);
        }
        for (double sb = w.rng.uniform(0, 100); sb < p.length(); sb += w.rng.uniform(60, 160)) {
          const PathPoint pp = p.at(sb);
          const double depth = w.rng.uniform(10, 25);
          const Eigen::Vector2d c = pp.offset(sgn * (edge + w.rng.uniform(25, 60) + depth / 2));
          const double width = w.rng.uniform(15, 40);
          const Eigen::Vector2d half(width / 2 + 0.5, depth / 2 + 0.5);
          if (w.rng.uniform() < density && w.grid.rectFree(c, half, pp.heading)) {
            addBuilding(w, c, pp.heading, width, depth, w.rng.uniform(6, 15));
            w.grid.markRect(c, half, pp.heading);
          }
        }
        if (sgn > 0)
          for (double sp = 20; sp < p.length(); sp += 45) {  // lamps on the median
            const Eigen::Vector2d q = p.at(sp).p;
            bp.cylinder({float(q.x()), float(q.y()), 0.9f}, {0, 0, 9.0f}, 0.12f, 8, w.mat.pole);
          }
      }
    }
  }
  // Fill the inside of blocks with some trees (parks), away from everything else.
  if (!w.roads.front().highway) {
    for (int i = 0; i < static_cast<int>(150 * density); ++i) {
      const Eigen::Vector2d q(w.rng.uniform(-230, 230), w.rng.uniform(-170, 170));
      if (w.grid.rectFree(q, {2.0, 2.0}, 0.0)) {
        tree(q);
        w.grid.markRect(q, {2.0, 2.0}, 0.0);
      }
    }
  }
  if (!trunks.triangles.empty()) w.addStatic(w.addMesh(std::move(trunks)), cls::kTrunk);
  if (!crowns.triangles.empty()) w.addStatic(w.addMesh(std::move(crowns)), cls::kVegetation);
  if (!poles.triangles.empty()) w.addStatic(w.addMesh(std::move(poles)), cls::kPole);
}

}  // namespace riw::synth
