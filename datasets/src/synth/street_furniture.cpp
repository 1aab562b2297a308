// Street furniture and low vegetation: what makes a real street scan more than road, walls and
// cars. On town sidewalks, near the kerb: bollard rows, sign posts, hydrants, wheelie and
// litter bins, bike racks; at the back edge: low walls, bar fences and hedges; bushes on the
// grass behind. On the motorway: delineator posts, direction signs, bushes and hedge rows on the
// verge. Everything stands on the surface (sidewalk or terrain height) and draws from its own
// random stream, so the rest of the layout does not change with it.
#include <algorithm>
#include <cmath>

#include "surface_builder.hpp"
#include "world.hpp"

namespace riw::synth {

void addStreetMaterials(WorldContext& w) {
  auto add = [&](const char* name, Eigen::Vector3f albedo, Texture tex, float scale, float contrast, float lidar,
                 float specular = 0.0f) {
    Material m = makeMaterial(name, albedo, tex, scale, contrast, lidar, specular);
    w.scene.materials.push_back(std::move(m));
    return static_cast<uint16_t>(w.scene.materials.size() - 1);
  };
  StreetMaterials& s = w.mat.street;
  s.galvanised = add("galvanised_steel", {0.55f, 0.56f, 0.58f}, Texture::kNoise, 0.3f, 0.1f, 0.55f, 0.3f);
  s.dark_metal = add("dark_metal", {0.10f, 0.11f, 0.12f}, Texture::kNoise, 0.3f, 0.1f, 0.18f, 0.2f);
  s.hydrant_red = add("hydrant_red", {0.55f, 0.06f, 0.04f}, Texture::kNoise, 0.2f, 0.15f, 0.35f, 0.25f);
  s.bin_green = add("bin_green", {0.06f, 0.20f, 0.10f}, Texture::kNoise, 0.3f, 0.1f, 0.20f, 0.1f);
  s.bin_grey = add("bin_grey", {0.22f, 0.23f, 0.24f}, Texture::kNoise, 0.3f, 0.1f, 0.25f, 0.1f);
  // Sign faces are retroreflective: the brightest returns of a real scan.
  s.sign_face = add("sign_face", {0.75f, 0.75f, 0.78f}, Texture::kNoise, 0.2f, 0.1f, 0.95f, 0.2f);
  s.sign_back = add("sign_back", {0.40f, 0.41f, 0.43f}, Texture::kNoise, 0.3f, 0.1f, 0.45f, 0.1f);
  s.brick_wall = add("brick_wall", {0.45f, 0.24f, 0.17f}, Texture::kBricks, 1.0f, 0.35f, 0.30f);
  s.concrete_wall = add("concrete_wall", {0.52f, 0.51f, 0.48f}, Texture::kConcrete, 1.6f, 0.3f, 0.35f);
  s.hedge = add("hedge", {0.07f, 0.18f, 0.05f}, Texture::kFoliage, 0.6f, 0.6f, 0.42f);
  s.bush = add("bush", {0.12f, 0.21f, 0.07f}, Texture::kFoliage, 0.8f, 0.55f, 0.45f);
  w.scene.materials[s.hedge].lidar_penetration = 0.08f;
  w.scene.materials[s.bush].lidar_penetration = 0.08f;
  s.delineator = add("delineator", {0.85f, 0.85f, 0.82f}, Texture::kNone, 1.0f, 0.0f, 0.85f);
  // More facades: plaster, office glass and concrete-panel styles, shop fronts and doors on
  // the ground floor (Material::texture_variant), next to the brick ones of addMaterials.
  struct Facade {
    const char* name;
    Eigen::Vector3f albedo;
    int style, ground;
    float scale, lidar, specular;
  };
  const Facade facades[] = {
      {"facade_plaster_cream", {0.75f, 0.70f, 0.60f}, 1, 1, 1.0f, 0.40f, 0.0f},
      {"facade_plaster_yellow", {0.78f, 0.68f, 0.42f}, 1, 2, 1.1f, 0.40f, 0.0f},
      {"facade_plaster_grey", {0.62f, 0.62f, 0.60f}, 1, 0, 0.9f, 0.38f, 0.0f},
      {"facade_plaster_salmon", {0.70f, 0.50f, 0.40f}, 1, 1, 1.2f, 0.38f, 0.0f},
      {"facade_office_dark", {0.30f, 0.32f, 0.35f}, 2, 1, 1.0f, 0.25f, 0.35f},
      {"facade_office_light", {0.58f, 0.58f, 0.55f}, 2, 0, 1.2f, 0.28f, 0.35f},
      {"facade_panels", {0.55f, 0.54f, 0.50f}, 3, 0, 1.0f, 0.35f, 0.0f},
      {"facade_panels_shops", {0.47f, 0.46f, 0.44f}, 3, 1, 1.1f, 0.35f, 0.0f},
      {"facade_brick_shops", {0.45f, 0.22f, 0.15f}, 0, 1, 1.0f, 0.35f, 0.0f},
      {"facade_brick_doors", {0.55f, 0.32f, 0.22f}, 0, 2, 1.2f, 0.35f, 0.0f},
  };
  for (const Facade& f : facades) {
    const uint16_t id = add(f.name, f.albedo, Texture::kFacade, f.scale, 0.35f, f.lidar, f.specular);
    w.scene.materials[id].texture_variant = static_cast<uint8_t>(f.style | (f.ground << 4));
    w.mat.facades.push_back(id);
  }
}

namespace {

/// Arc-length intervals already used on one side of a road (by trees, posts, furniture).
class SideSlots {
 public:
  explicit SideSlots(const std::vector<double>& taken) {
    for (double s : taken) used_.emplace_back(s - 1.2, s + 1.2);
  }
  bool free(double s0, double s1) const {
    for (const auto& u : used_)
      if (s1 > u.first && s0 < u.second) return false;
    return true;
  }
  void take(double s0, double s1) { used_.emplace_back(s0, s1); }

 private:
  std::vector<std::pair<double, double>> used_;
};

struct FurnitureMeshes {
  Mesh objects, signs, posts, fences, hedges;
  MeshBuilder bo{objects}, bs{signs}, bp{posts}, bf{fences}, bh{hedges};
  FurnitureMeshes() {
    objects.name = "street_objects";
    signs.name = "traffic_signs";
    posts.name = "sign_posts";
    fences.name = "walls_fences";
    hedges.name = "hedges_bushes";
  }
};

Eigen::Vector3f at(const PathPoint& p, double l, double z) {
  const Eigen::Vector2d q = p.offset(l);
  return {static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(z)};
}

class FurniturePlacer {
 public:
  FurniturePlacer(WorldContext& w, FurnitureMeshes& m) : w_(w), m_(m), rng_(hash3(w.config.seed, 0xF0A7ull, 1)) {}

  void townSide(const Road& r, double sgn, SideSlots& kerb, SideSlots& back);
  void motorwaySide(const Road& r, double sgn);

 private:
  double walkZ(const Road& r, double s, double l) const { return w_.surface.sidewalkHeight(r, s, l); }
  void bollards(const Road& r, double s, double l, int count);
  void signPost(const Road& r, double s, double l, double sgn);
  void hydrant(const Road& r, double s, double l);
  void bin(const Road& r, double s, double l);
  void bikeRack(const Road& r, double s, double l, double sgn, int count);
  void lowWall(const Road& r, double s0, double s1, double l0, double l1);
  void barFence(const Road& r, double s0, double s1, double l);
  void hedge(const Road& r, double s0, double s1, double l0, double l1, const SurfaceHeight& ground);
  void bush(const Eigen::Vector2d& q, double ground);

  WorldContext& w_;
  FurnitureMeshes& m_;
  Rng rng_;
};

void FurniturePlacer::bollards(const Road& r, double s, double l, int count) {
  const uint16_t mat = rng_.chance(0.5) ? w_.mat.street.dark_metal : w_.mat.street.galvanised;
  const float radius = static_cast<float>(rng_.uniform(0.07, 0.11)), h = static_cast<float>(rng_.uniform(0.75, 1.0));
  for (int k = 0; k < count; ++k) {
    const double sk = s + 1.5 * k;
    const PathPoint p = r.path.at(sk);
    m_.bo.cylinder(at(p, l, walkZ(r, sk, l) - 0.05), {0, 0, h + 0.05f}, radius, 10, mat);
  }
}

void FurniturePlacer::signPost(const Road& r, double s, double l, double sgn) {
  const PathPoint p = r.path.at(s);
  const double z0 = walkZ(r, s, l) - 0.05, h = rng_.uniform(2.2, 2.9);
  m_.bp.cylinder(at(p, l, z0), {0, 0, static_cast<float>(h + 0.2)}, 0.035f, 8, w_.mat.street.galvanised);
  // The plate faces the traffic on its side (right-hand traffic: drivers approach from -s on
  // the right side, from +s on the left), 3 cm thick, 3 cm in front of the post.
  const Eigen::Vector2d t(std::cos(p.heading), std::sin(p.heading));
  const Eigen::Vector2d towards = sgn < 0 ? -t : t;
  const Eigen::Vector2d c2 = p.offset(l) + 0.05 * towards;
  const Eigen::Vector3f c(static_cast<float>(c2.x()), static_cast<float>(c2.y()), static_cast<float>(z0 + h));
  const Eigen::Vector3f axis(static_cast<float>(towards.x() * 0.03), static_cast<float>(towards.y() * 0.03), 0.0f);
  if (rng_.chance(0.5)) {  // round
    m_.bs.cylinder(c - 0.5f * axis, axis, static_cast<float>(rng_.uniform(0.3, 0.4)), 16, w_.mat.street.sign_face);
  } else {  // square or rectangular plate, face towards the traffic
    const float half_w = static_cast<float>(rng_.uniform(0.3, 0.45)), half_h = static_cast<float>(rng_.uniform(0.3, 0.5));
    const float yaw = static_cast<float>(p.heading);
    m_.bs.box(c, {0.015f, half_w, half_h}, yaw, w_.mat.street.sign_face);
  }
}

void FurniturePlacer::hydrant(const Road& r, double s, double l) {
  const PathPoint p = r.path.at(s);
  const Eigen::Vector3f base = at(p, l, walkZ(r, s, l) - 0.03);
  const uint16_t mat = w_.mat.street.hydrant_red;
  m_.bo.cylinder(base, {0, 0, 0.58f}, 0.11f, 12, mat);
  m_.bo.cylinder(base + Eigen::Vector3f(0, 0, 0.58f), {0, 0, 0.12f}, 0.08f, 10, mat);
  const Eigen::Vector2d n = p.left();
  const Eigen::Vector3f side(static_cast<float>(n.x()), static_cast<float>(n.y()), 0.0f);
  for (float k : {-1.0f, 1.0f}) m_.bo.cylinder(base + Eigen::Vector3f(0, 0, 0.4f), 0.2f * k * side, 0.045f, 8, mat);
}

void FurniturePlacer::bin(const Road& r, double s, double l) {
  const PathPoint p = r.path.at(s);
  const double z0 = walkZ(r, s, l) - 0.02;
  if (rng_.chance(0.5)) {  // wheelie bin with a lid
    const uint16_t mat = rng_.chance(0.5) ? w_.mat.street.bin_green : w_.mat.street.bin_grey;
    const float yaw = static_cast<float>(p.heading + rng_.uniform(-0.3, 0.3));
    standingBox(m_.bo, at(p, l, z0), {0.30f, 0.36f, 0.5f}, yaw, mat);
    standingBox(m_.bo, at(p, l, z0 + 1.0), {0.33f, 0.39f, 0.03f}, yaw, mat);
  } else {  // litter bin on a post
    m_.bo.cylinder(at(p, l, z0), {0, 0, 0.45f}, 0.05f, 8, w_.mat.street.dark_metal);
    m_.bo.cylinder(at(p, l, z0 + 0.4), {0, 0, 0.55f}, 0.24f, 12, w_.mat.street.dark_metal);
  }
}

void FurniturePlacer::bikeRack(const Road& r, double s, double l, double sgn, int count) {
  // Inverted U's across the sidewalk, 0.9 m apart along it.
  const uint16_t mat = w_.mat.street.galvanised;
  for (int k = 0; k < count; ++k) {
    const double sk = s + 0.9 * k;
    const PathPoint p = r.path.at(sk);
    const double l_in = l, l_out = l + sgn * 0.7;
    const double z0 = walkZ(r, sk, l) - 0.03;
    const Eigen::Vector3f a = at(p, l_in, z0), b = at(p, l_out, z0);
    m_.bo.cylinder(a, {0, 0, 0.82f}, 0.025f, 6, mat);
    m_.bo.cylinder(b, {0, 0, 0.82f}, 0.025f, 6, mat);
    m_.bo.cylinder(a + Eigen::Vector3f(0, 0, 0.8f), b - a, 0.025f, 6, mat);
  }
}

void FurniturePlacer::lowWall(const Road& r, double s0, double s1, double l0, double l1) {
  const double h = rng_.uniform(0.45, 1.2);
  const uint16_t mat = rng_.chance(0.5) ? w_.mat.street.brick_wall : w_.mat.street.concrete_wall;
  roadSlab(m_.bf, r.path, s0, s1, 1.0, l0, l1, [&](double s, double l) { return walkZ(r, s, l) - 0.1; },
           [&, h](double s, double) { return walkZ(r, s, 0.5 * (l0 + l1)) + h; }, mat);
}

void FurniturePlacer::barFence(const Road& r, double s0, double s1, double l) {
  // Posts every 2 m, top and bottom rails, vertical bars every 12 cm: the LiDAR sees through it
  // in part, as through a real railing.
  const double h = rng_.uniform(0.9, 1.6);
  const uint16_t mat = rng_.chance(0.6) ? w_.mat.street.dark_metal : w_.mat.street.galvanised;
  for (double s = s0; s <= s1 + 1e-9; s += 0.12) {
    const PathPoint p = r.path.at(s);
    const double z0 = walkZ(r, s, l) - 0.05;
    const bool post = std::fmod(s - s0 + 1e-6, 2.0) < 0.12;
    const float half = post ? 0.035f : 0.01f;
    standingBox(m_.bf, at(p, l, z0), {half, half, static_cast<float>(0.5 * h + 0.025)}, static_cast<float>(p.heading), mat);
  }
  for (double zr : {0.12, h - 0.05})
    roadSlab(m_.bf, r.path, s0, s1, 1.0, l - 0.02, l + 0.02, [&, zr](double s, double) { return walkZ(r, s, l) + zr - 0.03; },
             [&, zr](double s, double) { return walkZ(r, s, l) + zr + 0.03; }, mat);
}

void FurniturePlacer::hedge(const Road& r, double s0, double s1, double l0, double l1, const SurfaceHeight& ground) {
  const double h = rng_.uniform(0.7, 1.6);
  roadSlab(m_.bh, r.path, s0, s1, 0.5, l0, l1, [&](double s, double l) { return ground(s, l) - 0.1; },
           [&, h](double s, double l) { return ground(s, l) + h; }, w_.mat.street.hedge, 0.09, &rng_);
}

void FurniturePlacer::bush(const Eigen::Vector2d& q, double ground) {
  const float rad = static_cast<float>(rng_.uniform(0.4, 1.2));
  const Eigen::Vector3f c(static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(ground) + 0.6f * rad);
  m_.bh.blob(c, {rad, rad * static_cast<float>(rng_.uniform(0.8, 1.3)), 0.75f * rad}, 2, 0.25f, rng_, w_.mat.street.bush);
}

void FurniturePlacer::townSide(const Road& r, double sgn, SideSlots& kerb, SideSlots& back) {
  const double density = w_.config.clutter_density, chw = r.carriageHalfWidth(), e = chw + r.sidewalk_width;
  const double L = r.path.length();
  // Kerb zone: one item every 6-20 m (scaled by the density).
  for (double s = rng_.uniform(2, 8); s < L - 8; s += rng_.uniform(6, 20) / density) {
    if (r.inCrossing(s, 3.0) || r.inCrossing(s + 6.0, 3.0)) continue;
    const double l = sgn * (chw + rng_.uniform(0.35, 0.55));
    const double u = rng_.uniform();
    if (u < 0.22) {
      const int n = rng_.uniform() < 0.5 ? 3 : rng_.uniformInt(4, 6);
      if (!kerb.free(s - 0.5, s + 1.5 * n)) continue;
      bollards(r, s, l, n);
      kerb.take(s - 0.5, s + 1.5 * n);
    } else if (u < 0.5) {
      if (!kerb.free(s - 0.5, s + 0.5)) continue;
      signPost(r, s, l, sgn);
      kerb.take(s - 0.5, s + 0.5);
    } else if (u < 0.62) {
      if (!kerb.free(s - 0.5, s + 0.5)) continue;
      hydrant(r, s, l);
      kerb.take(s - 0.5, s + 0.5);
    } else if (u < 0.85) {
      if (!kerb.free(s - 0.6, s + 0.6)) continue;
      bin(r, s, l);
      kerb.take(s - 0.6, s + 0.6);
    } else {
      const int n = rng_.uniformInt(3, 5);
      if (!kerb.free(s - 0.5, s + 0.9 * n) || !back.free(s - 0.5, s + 0.9 * n)) continue;
      bikeRack(r, s, sgn * (chw + 0.45), sgn, n);
      kerb.take(s - 0.5, s + 0.9 * n);
    }
  }
  // Back edge: runs of wall, fence or hedge 4-14 m long with gaps.
  for (double s = rng_.uniform(0, 6); s < L - 4; s += rng_.uniform(3, 15) / density) {
    const double len = rng_.uniform(4, 14), s1 = std::min(s + len, L);
    if (r.inCrossing(s, 2.0) || r.inCrossing(s1, 2.0) || !back.free(s, s1)) continue;
    const double u = rng_.uniform();
    if (u < 0.3) {
      const double t = rng_.uniform(0.22, 0.35);
      lowWall(r, s, s1, sgn > 0 ? e - t : -e, sgn > 0 ? e : -e + t);
    } else if (u < 0.55) {
      barFence(r, s, s1, sgn * (e - 0.05));
    } else if (u < 0.85) {
      const double d = rng_.uniform(0.6, 1.0);
      hedge(r, s, s1, sgn > 0 ? e - d : -e, sgn > 0 ? e : -e + d,
            [&](double ss, double ll) { return walkZ(r, ss, ll); });
    } else {
      s = s1;  // a gap
      continue;
    }
    back.take(s, s1);
    s = s1;
  }
  // Bushes on the grass between the sidewalk and the buildings.
  for (double s = rng_.uniform(0, 10); s < L; s += rng_.uniform(5, 18) / density) {
    const Eigen::Vector2d q = r.path.at(s).offset(sgn * (e + rng_.uniform(1.2, 3.0)));
    if (r.inCrossing(s, 6.0) || !w_.grid.free(q)) continue;
    bush(q, w_.surface.naturalTerrain(q) - 0.1);
  }
}

void FurniturePlacer::motorwaySide(const Road& r, double sgn) {
  const double density = w_.config.clutter_density, chw = r.carriageHalfWidth(), L = r.path.length();
  // Delineator posts every 50 m between the edge line and the guard rail.
  for (double s = rng_.uniform(0, 50); s < L; s += 50.0) {
    const PathPoint p = r.path.at(s);
    const double l = sgn * (chw + 0.35);
    standingBox(m_.bp, at(p, l, w_.surface.carriageHeight(r, s, sgn * chw) - 0.1), {0.06f, 0.06f, 0.6f},
                static_cast<float>(p.heading), w_.mat.street.delineator);
  }
  // Direction signs on two posts beyond the rail, every few hundred metres.
  for (double s = rng_.uniform(100, 300); s < L; s += rng_.uniform(250, 600) / density) {
    const PathPoint p = r.path.at(s);
    const double l = sgn * (chw + 3.0), z0 = w_.surface.naturalTerrain(p.offset(l)) - 0.2;
    const double half_w = rng_.uniform(1.2, 2.2), half_h = rng_.uniform(0.7, 1.1), bottom = rng_.uniform(2.0, 2.8);
    for (double k : {-1.0, 1.0})
      m_.bp.cylinder(at(p, l + k * (half_w - 0.3), z0), {0, 0, static_cast<float>(bottom + 2 * half_h + 0.2)}, 0.06f, 8,
                     w_.mat.street.galvanised);
    const Eigen::Vector2d t(std::cos(p.heading), std::sin(p.heading));
    const Eigen::Vector2d c2 = p.offset(l) + (sgn < 0 ? -0.1 : 0.1) * t;
    const Eigen::Vector3f c(static_cast<float>(c2.x()), static_cast<float>(c2.y()), static_cast<float>(z0 + bottom + half_h));
    m_.bs.box(c, {0.03f, static_cast<float>(half_w), static_cast<float>(half_h)}, static_cast<float>(p.heading),
              w_.mat.street.sign_face);
  }
  // Bushes and hedge rows on the verge.
  for (double s = rng_.uniform(0, 15); s < L; s += rng_.uniform(6, 25) / density) {
    const Eigen::Vector2d q = r.path.at(s).offset(sgn * (chw + rng_.uniform(2.5, 14.0)));
    bush(q, w_.surface.naturalTerrain(q) - 0.1);
  }
  for (double s = rng_.uniform(0, 80); s < L - 40; s += rng_.uniform(80, 250) / density) {
    const double l0 = chw + rng_.uniform(4.0, 8.0), l1 = l0 + rng_.uniform(1.0, 2.0);
    hedge(r, s, s + rng_.uniform(10, 40), sgn > 0 ? l0 : -l1, sgn > 0 ? l1 : -l0,
          [&](double ss, double ll) { return w_.surface.naturalTerrain(r.path.at(ss).offset(ll)); });
  }
}

}  // namespace

void buildStreetFurniture(WorldContext& w, const std::vector<std::vector<double>>& taken) {
  if (w.config.clutter_density <= 0) return;
  FurnitureMeshes m;
  FurniturePlacer placer(w, m);
  for (size_t ri = 0; ri < w.roads.size(); ++ri) {
    const Road& r = w.roads[ri];
    for (double sgn : {-1.0, 1.0}) {
      if (r.highway) {
        placer.motorwaySide(r, sgn);
      } else if (r.sidewalk_width > 0) {
        const std::vector<double>& t = taken[2 * ri + (sgn > 0 ? 1 : 0)];
        SideSlots kerb(t), back(t);
        placer.townSide(r, sgn, kerb, back);
      }
    }
  }
  auto add = [&](Mesh& mesh, uint16_t c) {
    if (!mesh.triangles.empty()) w.addStatic(w.addMesh(std::move(mesh)), c);
  };
  add(m.objects, cls::kOtherObject);
  add(m.signs, cls::kTrafficSign);
  add(m.posts, cls::kPole);
  add(m.fences, cls::kFence);
  add(m.hedges, cls::kVegetation);
}

}  // namespace riw::synth
