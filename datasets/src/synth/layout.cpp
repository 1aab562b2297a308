// Static world: road surfaces (subdivided, following slopes, camber and micro-relief), lane
// markings, kerbs and sidewalks, highway barriers, buildings with textured facades, trees and
// poles. The terrain is terrain.cpp's, the street furniture street_furniture.cpp's.
#include <cmath>

#include "surface_builder.hpp"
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

/// A painted strip (lane marking) of `width` centred at `lateral`, 12 mm above the road's
/// surface (its micro-relief included), sampled like the road.
void paintStrip(MeshBuilder& b, const WorldContext& w, const Road& r, double s0, double s1, double lateral, double width,
                uint16_t mat) {
  roadGrid(b, r.path, s0, s1, 0.5, {lateral - width / 2, lateral + width / 2},
           [&](double s, double l) { return w.surface.roadHeight(r, s, l) + 0.012; }, mat);
}

void dashes(MeshBuilder& b, const WorldContext& w, const Road& r, double s0, double s1, double lateral, double width,
            double dash, double gap, uint16_t mat) {
  for (double s = s0; s + dash <= s1; s += dash + gap) paintStrip(b, w, r, s, s + dash, lateral, width, mat);
}

}  // namespace

void buildRoadGeometry(WorldContext& w) {
  Mesh road, marks, walk, kerbs, barrier;
  road.name = "road";
  marks.name = "lane_markings";
  walk.name = "sidewalks";
  kerbs.name = "kerbs";
  barrier.name = "barriers";
  MeshBuilder br(road), bm(marks), bw(walk), bk(kerbs), bb(barrier);
  const RoadSurface& surf = w.surface;
  for (const Road& r : w.roads) {
    const RoadPath& p = r.path;
    const double L = p.length(), chw = r.carriageHalfWidth();
    // Subdivided carriageway (0.5 m in town, 1 m x 0.75 m on the motorway) with a vertex row on
    // the crown, so camber, slope and micro-relief are all in the geometry.
    const double ds = r.highway ? 1.0 : 0.5, dl = r.highway ? 0.75 : 0.5;
    std::vector<double> ls = evenSamples(-chw, 0.0, dl);
    for (double l : evenSamples(0.0, chw, dl)) if (l > 0) ls.push_back(l);
    const SurfaceHeight road_z = [&](double s, double l) { return surf.roadHeight(r, s, l); };
    roadGrid(br, p, 0, L, ds, ls, road_z, w.mat.asphalt);
    for (const auto& iv : freeIntervals(r, 1.0)) {
      const double s0 = iv.x(), s1 = iv.y();
      if (s1 - s0 < 2.0) continue;
      // Centre line (dashed in town, double solid on the motorway is the barrier), lane
      // dividers dashed, edge lines solid.
      if (!r.highway) dashes(bm, w, r, s0, s1, 0.0, 0.12, 3.0, 5.0, w.mat.marking);
      for (int k = 1; k < r.lanes; ++k)
        for (double sgn : {-1.0, 1.0}) dashes(bm, w, r, s0, s1, sgn * k * r.lane_width, 0.15, 3.0, 9.0, w.mat.marking);
      for (double sgn : {-1.0, 1.0}) paintStrip(bm, w, r, s0, s1, sgn * (r.lanes * r.lane_width + 0.1), 0.15, w.mat.marking);
      if (r.sidewalk_width > 0) {
        const SurfaceHeight walk_z = [&](double s, double l) { return surf.sidewalkHeight(r, s, l); };
        const SurfaceHeight gutter_z = [&](double s, double l) { return surf.roadHeight(r, s, l) - 0.02; };
        const SurfaceHeight under_z = [&](double s, double l) { return surf.sidewalkHeight(r, s, l) - 0.45; };
        for (double sgn : {-1.0, 1.0}) {
          const double a = sgn * chw, k = sgn * (chw + 0.15), e = sgn * (chw + r.sidewalk_width);
          // Kerb: vertical face from the gutter up to the kerb top, a 15 cm kerb stone, then the
          // sidewalk; its back and its ends (at crossings) go down into the ground.
          roadWall(bk, p, s0, s1, 1.0, a, gutter_z, walk_z, w.mat.kerb);
          roadGrid(bk, p, s0, s1, 1.0, {std::min(a, k), std::max(a, k)}, walk_z, w.mat.kerb);
          roadGrid(bw, p, s0, s1, 1.0, evenSamples(std::min(k, e), std::max(k, e), 0.75), walk_z, w.mat.sidewalk);
          roadWall(bw, p, s0, s1, 1.0, e, under_z, walk_z, w.mat.sidewalk);
          for (double se : {s0, s1}) roadEndCap(bk, p, se, std::min(a, e), std::max(a, e), gutter_z, walk_z, w.mat.kerb);
        }
      }
      if (r.highway) {
        // Median: concrete barrier 0.9 m high; outer guard rails on posts.
        const SurfaceHeight base = [&](double s, double) { return surf.carriageHeight(r, s, 0.0) - 0.05; };
        const SurfaceHeight top = [&](double s, double) { return surf.carriageHeight(r, s, 0.0) + 0.9; };
        roadSlab(bb, p, s0, s1, 4.0, -0.3, 0.3, base, top, w.mat.barrier);
        for (double sgn : {-1.0, 1.0}) {
          const double l = sgn * (chw + 0.6);
          const SurfaceHeight rail_lo = [&](double s, double) { return surf.carriageHeight(r, s, sgn * chw) + 0.45; };
          const SurfaceHeight rail_hi = [&](double s, double) { return surf.carriageHeight(r, s, sgn * chw) + 0.8; };
          roadWall(bb, p, s0, s1, 4.0, l, rail_lo, rail_hi, w.mat.rail);
          for (double s = s0; s < s1; s += 4.0) {
            const Eigen::Vector2d q = p.at(s).offset(l + sgn * 0.08);
            const double z0 = surf.carriageHeight(r, s, sgn * chw) - 0.3;
            standingBox(bb, {float(q.x()), float(q.y()), float(z0)}, {0.06f, 0.06f, 0.55f}, 0.0f, w.mat.rail);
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
  if (!kerbs.triangles.empty()) w.addStatic(w.addMesh(std::move(kerbs)), cls::kSidewalk);
  if (!barrier.triangles.empty()) w.addStatic(w.addMesh(std::move(barrier)), cls::kFence);
}

namespace {

void addBuilding(WorldContext& w, const Eigen::Vector2d& c, const Eigen::Vector2d& front, double yaw, double width,
                 double depth, double height) {
  Mesh m;
  m.name = "building";
  MeshBuilder b(m);
  const uint16_t facade = w.mat.facades[static_cast<size_t>(w.rng.uniformInt(0, static_cast<int>(w.mat.facades.size()) - 1))];
  const float hx = static_cast<float>(width / 2), hy = static_cast<float>(depth / 2), h = static_cast<float>(height);
  // Object-frame z = 0 is the street level in front of the facade (the facade texture's ground
  // floor starts there); the walls reach down below the lowest ground under the footprint.
  const Eigen::Vector2d ax(std::cos(yaw), std::sin(yaw)), ay(-std::sin(yaw), std::cos(yaw));
  const double street = w.surface.elevation(front) + 0.05;
  double lowest = street;
  for (double u : {-1.0, 1.0})
    for (double v : {-1.0, 1.0}) lowest = std::min(lowest, w.surface.elevation(c + u * hx * ax + v * hy * ay));
  const float z0 = static_cast<float>(lowest - street - 0.6);
  b.hexahedron({Eigen::Vector3f(-hx, -hy, z0), {hx, -hy, z0}, {hx, hy, z0}, {-hx, hy, z0}, {-hx, -hy, h}, {hx, -hy, h},
                {hx, hy, h}, {-hx, hy, h}},
               {w.mat.roof, w.mat.roof, facade, facade, facade, facade});
  const SE3 pose(Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())), Eigen::Vector3d(c.x(), c.y(), street));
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
  const RoadSurface& surf = w.surface;
  // The crowns' extra blobs draw from their own stream, so the layout's draws stay as they were.
  Rng crown_rng(hash3(w.config.seed, 0xC80A1ull, 0));
  auto tree = [&](const Eigen::Vector2d& q, double ground) {
    const float trunk_h = static_cast<float>(w.rng.uniform(2.2, 3.8)), trunk_r = static_cast<float>(w.rng.uniform(0.12, 0.25));
    const float z0 = static_cast<float>(ground - 0.1);
    bt.cylinder({float(q.x()), float(q.y()), z0}, {0, 0, trunk_h + 0.6f}, trunk_r, 8, w.mat.bark);
    const float cr = static_cast<float>(w.rng.uniform(1.4, 2.8));
    const Eigen::Vector3f top(float(q.x()), float(q.y()), z0 + 0.1f + trunk_h + cr * 0.8f);
    bc.blob(top, {cr, cr, cr * 1.1f}, 2, 0.18f, w.rng, w.mat.foliage);
    // A crown is several overlapping masses, not one sphere: 2-4 smaller blobs around the main one.
    const int extra = crown_rng.uniformInt(2, 4);
    for (int k = 0; k < extra; ++k) {
      const double ang = crown_rng.uniform(0, 2 * M_PI), rad = crown_rng.uniform(0.45, 0.8) * cr;
      const float sr = static_cast<float>(crown_rng.uniform(0.45, 0.7)) * cr;
      const Eigen::Vector3f off(float(rad * std::cos(ang)), float(rad * std::sin(ang)), float(crown_rng.uniform(-0.5, 0.5) * cr));
      bc.blob(top + off, {sr, sr, sr * float(crown_rng.uniform(0.8, 1.2))}, 1, 0.22f, crown_rng, w.mat.foliage);
    }
  };
  // Arc lengths taken by trees and lamp posts, per road side (street furniture avoids them).
  std::vector<std::vector<double>> taken(2 * w.roads.size());
  for (size_t ri = 0; ri < w.roads.size(); ++ri) {
    const Road& r = w.roads[ri];
    const RoadPath& p = r.path;
    const double edge = r.totalHalfWidth();
    for (double sgn : {-1.0, 1.0}) {
      std::vector<double>& side_taken = taken[2 * ri + (sgn > 0 ? 1 : 0)];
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
            addBuilding(w, c, pp.offset(sgn * (edge + setback)), pp.heading, width, depth, height);
            w.grid.markRect(c, half, pp.heading);
          }
          s += width + (w.rng.chance(0.25) ? w.rng.uniform(6, 14) : w.rng.uniform(0.0, 3.0));
        }
        // Street trees on the sidewalk and lamp poles at the kerb.
        for (double st = w.rng.uniform(0, 10); st < p.length(); st += w.rng.uniform(12, 26)) {
          if (r.inCrossing(st, 4.0) || w.rng.uniform() > density) continue;
          const double l = sgn * (edge - 0.7);
          tree(p.at(st).offset(l), surf.sidewalkHeight(r, st, l));
          side_taken.push_back(st);
        }
        for (double sp = w.rng.uniform(0, 15); sp < p.length(); sp += w.rng.uniform(25, 40)) {
          if (r.inCrossing(sp, 3.0)) continue;
          const PathPoint pp = p.at(sp);
          const double l = sgn * (r.carriageHalfWidth() + 0.4);
          const Eigen::Vector2d q = pp.offset(l);
          const float z0 = static_cast<float>(surf.sidewalkHeight(r, sp, l) - 0.05);
          bp.cylinder({float(q.x()), float(q.y()), z0}, {0, 0, 7.05f}, 0.09f, 8, w.mat.pole);
          const Eigen::Vector2d arm = -sgn * pp.left();
          bp.cylinder({float(q.x()), float(q.y()), z0 + 6.95f}, {float(arm.x() * 1.8), float(arm.y() * 1.8), 0.0f}, 0.05f, 6,
                      w.mat.pole);
          side_taken.push_back(sp);
        }
      } else {
        // Motorway: clumps of trees and occasional far buildings beyond the guard rails.
        for (double st = w.rng.uniform(0, 20); st < p.length(); st += w.rng.uniform(8, 30)) {
          const Eigen::Vector2d q = p.at(st).offset(sgn * (edge + w.rng.uniform(6, 30)));
          if (w.grid.free(q) && w.rng.uniform() < density) tree(q, surf.naturalTerrain(q));
        }
        for (double sb = w.rng.uniform(0, 100); sb < p.length(); sb += w.rng.uniform(60, 160)) {
          const PathPoint pp = p.at(sb);
          const double depth = w.rng.uniform(10, 25);
          const double off = edge + w.rng.uniform(25, 60);
          const Eigen::Vector2d c = pp.offset(sgn * (off + depth / 2));
          const double width = w.rng.uniform(15, 40);
          const Eigen::Vector2d half(width / 2 + 0.5, depth / 2 + 0.5);
          if (w.rng.uniform() < density && w.grid.rectFree(c, half, pp.heading)) {
            addBuilding(w, c, pp.offset(sgn * off), pp.heading, width, depth, w.rng.uniform(6, 15));
            w.grid.markRect(c, half, pp.heading);
          }
        }
        if (sgn > 0)
          for (double sp = 20; sp < p.length(); sp += 45) {  // lamps on the median
            const Eigen::Vector2d q = p.at(sp).p;
            const float z0 = static_cast<float>(surf.carriageHeight(r, sp, 0.0) + 0.9);
            bp.cylinder({float(q.x()), float(q.y()), z0}, {0, 0, 9.0f}, 0.12f, 8, w.mat.pole);
          }
      }
    }
  }
  // Fill the inside of blocks with some trees (parks), away from everything else.
  if (!w.roads.front().highway) {
    for (int i = 0; i < static_cast<int>(150 * density); ++i) {
      const Eigen::Vector2d q(w.rng.uniform(-230, 230), w.rng.uniform(-170, 170));
      if (w.grid.rectFree(q, {2.0, 2.0}, 0.0)) {
        tree(q, surf.naturalTerrain(q));
        w.grid.markRect(q, {2.0, 2.0}, 0.0);
      }
    }
  }
  if (!trunks.triangles.empty()) w.addStatic(w.addMesh(std::move(trunks)), cls::kTrunk);
  if (!crowns.triangles.empty()) w.addStatic(w.addMesh(std::move(crowns)), cls::kVegetation);
  if (!poles.triangles.empty()) w.addStatic(w.addMesh(std::move(poles)), cls::kPole);
  buildStreetFurniture(w, taken);
}

}  // namespace riw::synth
