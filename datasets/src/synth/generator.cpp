// Scenario assembly: materials, the road network of each scenario and the generation order.
#include <riw/core/config.hpp>
#include <riw/core/error.hpp>
#include <riw/datasets/synth/generator.hpp>

#include <cmath>

#include "world.hpp"

namespace riw::synth {

Scenario parseScenario(const std::string& name) {
  if (name == "urban") return Scenario::kUrban;
  if (name == "highway") return Scenario::kHighway;
  if (name == "jam") return Scenario::kJam;
  throw Error("unknown scenario '" + name + "' (expected urban, highway or jam)");
}

std::string scenarioName(Scenario s) {
  switch (s) {
    case Scenario::kUrban: return "urban";
    case Scenario::kHighway: return "highway";
    case Scenario::kJam: return "jam";
  }
  return "urban";
}

void ScenarioConfig::read(ConfigReader& section) {
  std::string name = scenarioName(scenario);
  section.getChoice("scenario", name, {"urban", "highway", "jam"});
  scenario = parseScenario(name);
  section.get("seed", seed);
  section.get("frames", frames, size_t{1}, size_t{1000000});
  section.get("frame_rate", frame_rate, 1.0, 100.0);
  section.get("moving", moving, -1, 500);
  section.get("parked", parked, -1, 2000);
  section.get("speed", ego_speed);
  if (ego_speed != -1 && (ego_speed < 0.5 || ego_speed > 40)) throw Error("scene.speed must be in [0.5, 40] m/s");
  section.get("building_density", building_density, 0.0, 4.0);
  section.get("image_width", image_width, 16, 8192);
  section.get("image_height", image_height, 16, 8192);
  section.get("max_grade", max_grade, 0.0, 0.15);
  section.get("grade_wavelength", grade_wavelength, 50.0, 5000.0);
  section.get("camber", camber, 0.0, 0.08);
  section.get("road_roughness", road_roughness, 0.0, 0.05);
  section.get("terrain_relief", terrain_relief, 0.0, 0.5);
  section.get("kerb_height", kerb_height, 0.0, 0.3);
  section.get("clutter_density", clutter_density, 0.0, 4.0);
  sky.read(section.section("sky"));
  camera_effects.read(section.section("camera_effects"));
}

uint32_t WorldContext::addMesh(Mesh mesh) {
  finalizeBounds(mesh);
  scene.meshes.push_back(std::move(mesh));
  return static_cast<uint32_t>(scene.meshes.size() - 1);
}

void WorldContext::addStatic(uint32_t mesh, uint16_t cls, const SE3& pose, uint16_t instance, const std::string& role) {
  SceneObject o;
  o.mesh = mesh;
  o.semantic_class = cls;
  o.pose = pose;
  o.instance_id = instance;
  o.role = role;
  scene.objects.push_back(std::move(o));
}

SE3 WorldContext::lanePose(int road, double s, double lateral, bool forward) const {
  return surface.vehiclePose(roads[static_cast<size_t>(road)], s, lateral, forward);
}

double WorldContext::sAt(const LaneMotion& m, double t) const {
  const double f = (t - times.front()) / dt;
  if (f <= 0) return m.s.front();
  const size_t i = static_cast<size_t>(f);
  if (i + 1 >= m.s.size()) return m.s.back();
  const double a = f - static_cast<double>(i);
  return m.s[i] + a * (m.s[i + 1] - m.s[i]);
}

void addMaterials(WorldContext& w) {
  auto add = [&](Material m) {
    w.scene.materials.push_back(std::move(m));
    return static_cast<uint16_t>(w.scene.materials.size() - 1);
  };
  // LiDAR reflectivities are KITTI-like remissions (road ~0.3 after the incidence and range
  // terms of lidar_scan.cpp, markings brighter), not albedos.
  Material asphalt = makeMaterial("asphalt", {0.11f, 0.11f, 0.115f}, Texture::kAsphalt, 1.0f, 0.45f, 0.42f);
  asphalt.is_road = true;
  w.mat.asphalt = add(asphalt);
  Material marking = makeMaterial("lane_marking", {0.75f, 0.75f, 0.72f}, Texture::kMarking, 0.5f, 0.15f, 0.90f);
  marking.is_road = true;
  w.mat.marking = add(marking);
  w.mat.sidewalk = add(makeMaterial("sidewalk", {0.42f, 0.40f, 0.37f}, Texture::kConcrete, 1.0f, 0.35f, 0.45f));
  w.mat.kerb = add(makeMaterial("kerb", {0.55f, 0.55f, 0.53f}, Texture::kNoise, 0.3f, 0.2f, 0.45f));
  Material grass = makeMaterial("grass", {0.16f, 0.24f, 0.08f}, Texture::kGrass, 1.0f, 0.35f, 0.50f);
  grass.lidar_penetration = 0.05f;  // returns from the blades, not the soil
  w.mat.terrain = add(grass);
  w.mat.roof = add(makeMaterial("roof", {0.25f, 0.18f, 0.16f}, Texture::kNoise, 1.0f, 0.3f, 0.25f));
  w.mat.bark = add(makeMaterial("bark", {0.22f, 0.15f, 0.09f}, Texture::kBark, 1.0f, 0.5f, 0.25f));
  Material foliage = makeMaterial("foliage", {0.10f, 0.22f, 0.06f}, Texture::kFoliage, 1.0f, 0.5f, 0.45f);
  foliage.lidar_penetration = 0.08f;  // leaves in depth
  w.mat.foliage = add(foliage);
  Material pole = makeMaterial("pole", {0.35f, 0.36f, 0.38f}, Texture::kNoise, 0.5f, 0.1f, 0.55f);
  pole.specular = 0.2f;
  w.mat.pole = add(pole);
  w.mat.barrier = add(makeMaterial("concrete_barrier", {0.55f, 0.54f, 0.50f}, Texture::kNoise, 0.5f, 0.25f, 0.35f));
  Material rail = makeMaterial("guard_rail", {0.60f, 0.62f, 0.64f}, Texture::kNone, 1.0f, 0.0f, 0.65f);
  rail.specular = 0.4f;
  w.mat.rail = add(rail);
  const Eigen::Vector3f facade_colours[] = {
      {0.45f, 0.20f, 0.13f}, {0.62f, 0.55f, 0.42f}, {0.50f, 0.50f, 0.48f}, {0.70f, 0.62f, 0.50f}, {0.35f, 0.28f, 0.24f}};
  int k = 0;
  for (const auto& c : facade_colours) {
    Material f = makeMaterial("facade", c, Texture::kFacade, 1.0f + 0.1f * static_cast<float>(k), 0.35f, 0.35f);
    f.name = "facade_" + std::to_string(k++);
    w.mat.facades.push_back(add(f));
  }
  // Cars (car_models.hpp): clear-coated paint (solid, and metallic with a tinted broad lobe),
  // dark glass that reflects the sky, lamps behind clear covers, black plastic trim.
  Material paint = makeMaterial("car_paint", {0.5f, 0.5f, 0.5f}, Texture::kNone, 1.0f, 0.0f, 0.45f);
  paint.tintable = true;
  paint.specular = 0.15f;
  paint.shininess = 40.0f;
  paint.clearcoat = 1.0f;
  w.mat.car.paint = add(paint);
  Material metallic = paint;
  metallic.name = "car_paint_metallic";
  metallic.specular = 0.35f;
  metallic.shininess = 18.0f;
  metallic.metallic = 0.85f;
  w.mat.car_paint_metallic = add(metallic);
  Material glass = makeMaterial("car_glass", {0.035f, 0.04f, 0.045f}, Texture::kNone, 1.0f, 0.0f, 0.06f);
  glass.clearcoat = 1.0f;
  glass.specular = 0.8f;  // a sun glint only (and the LiDAR's specular loss on glass)
  glass.shininess = 800.0f;
  w.mat.car.glass = add(glass);
  w.mat.car.tyre = add(makeMaterial("tyre", {0.03f, 0.03f, 0.03f}, Texture::kNone, 1.0f, 0.0f, 0.05f));
  Material rim = makeMaterial("car_rim", {0.32f, 0.33f, 0.34f}, Texture::kNone, 1.0f, 0.0f, 0.60f);
  rim.specular = 0.3f;
  rim.shininess = 30.0f;
  rim.metallic = 1.0f;
  w.mat.car.rim = add(rim);
  Material headlight = makeMaterial("car_headlight", {0.60f, 0.60f, 0.58f}, Texture::kNone, 1.0f, 0.0f, 0.70f);
  headlight.clearcoat = 1.0f;
  w.mat.car.headlight = add(headlight);
  Material taillight = makeMaterial("car_taillight", {0.45f, 0.03f, 0.03f}, Texture::kNone, 1.0f, 0.0f, 0.70f);
  taillight.clearcoat = 1.0f;
  w.mat.car.taillight = add(taillight);
  Material trim = makeMaterial("car_trim", {0.05f, 0.05f, 0.055f}, Texture::kNone, 1.0f, 0.0f, 0.20f);
  trim.specular = 0.08f;
  trim.shininess = 20.0f;
  w.mat.car.trim = add(trim);
  w.mat.car.plate = add(makeMaterial("car_plate", {0.60f, 0.60f, 0.56f}, Texture::kNone, 1.0f, 0.0f, 0.90f));  // retroreflective
  Material cargo = makeMaterial("truck_cargo_box", {0.62f, 0.62f, 0.60f}, Texture::kNone, 1.0f, 0.0f, 0.50f);
  cargo.specular = 0.1f;
  cargo.shininess = 30.0f;
  cargo.clearcoat = 0.3f;
  w.mat.car.cargo = add(cargo);
}

void buildRoads(WorldContext& w) {
  const bool jam = w.config.scenario == Scenario::kJam;
  if (w.config.scenario == Scenario::kHighway) {
    // A long motorway with gentle curves (radius 600-1200 m), 3 lanes per direction.
    const double needed = w.cruise * 1.6 * static_cast<double>(w.config.frames) / w.config.frame_rate + 1200.0;
    RoadPath path({0.0, 0.0}, 0.0);
    double len = 0;
    int k = 0;
    while (len < needed) {
      const double straight = w.rng.uniform(250, 500);
      const double radius = w.rng.uniform(600, 1200), angle = (k++ % 2 ? -1 : 1) * w.rng.uniform(0.15, 0.35);
      path.straight(straight).arc(radius, angle);
      len += straight + radius * std::abs(angle);
    }
    Road r(path);
    r.lanes = 3;
    r.lane_width = 3.75;
    r.parking_width = 1.0;  // hard shoulder, no parking
    r.highway = true;
    w.roads.push_back(r);
    return;
  }
  // Town: a closed rounded-rectangle loop (the ego's route, for loop closure) with two cross
  // streets that make four intersections on the loop and one inside it.
  const double W = 320, H = 200, R = 40;
  RoadPath loop({0.0, -H / 2}, 0.0);
  loop.straight((W - 2 * R) / 2)
      .arc(R, M_PI / 2)
      .straight(H - 2 * R)
      .arc(R, M_PI / 2)
      .straight(W - 2 * R)
      .arc(R, M_PI / 2)
      .straight(H - 2 * R)
      .arc(R, M_PI / 2)
      .straight((W - 2 * R) / 2)
      .close();
  const int lanes = jam ? 2 : 1;
  const double lane_w = jam ? 3.25 : 3.5;
  auto town = [&](RoadPath p) {
    Road r(std::move(p));
    r.lanes = lanes;
    r.lane_width = lane_w;
    r.parking_width = 2.2;
    r.sidewalk_width = 3.0;
    return r;
  };
  w.roads.push_back(town(loop));
  RoadPath north({60.0, -H / 2 - 150}, M_PI / 2);
  north.straight(H + 300);
  w.roads.push_back(town(north));
  RoadPath east({-W / 2 - 150, 10.0}, 0.0);
  east.straight(W + 300);
  w.roads.push_back(town(east));
}

namespace {
/// Finds where roads cross and stores the arc-length intervals on each road.
void findCrossings(WorldContext& w) {
  for (size_t a = 0; a < w.roads.size(); ++a) {
    Road& ra = w.roads[a];
    for (size_t b = 0; b < w.roads.size(); ++b) {
      if (a == b) continue;
      const Road& rb = w.roads[b];
      bool inside = false;
      double begin = 0;
      const auto ss = ra.path.samples(0.5);
      for (double s : ss) {
        double sb, lat;
        rb.path.project(ra.path.at(s).p, sb, lat);
        const bool on = std::abs(lat) < rb.totalHalfWidth() + 0.5 && sb > 0.0 && sb < rb.path.length();
        if (on && !inside) begin = s;
        if (!on && inside) ra.crossings.emplace_back(begin, s);
        inside = on;
      }
      if (inside) ra.crossings.emplace_back(begin, ss.back());
    }
  }
}
}  // namespace

Scene generateScene(const ScenarioConfig& config) {
  if (config.frames == 0) throw Error("synth: frames must be positive");
  if (config.frame_rate <= 0) throw Error("synth: frame rate must be positive");
  Scene scene;
  scene.scenario = scenarioName(config.scenario);
  scene.seed = config.seed;
  scene.frames = config.frames;
  scene.frame_rate = config.frame_rate;
  scene.calib = kittiSequence00Calibration();
  scene.image_width = config.image_width;
  scene.image_height = config.image_height;
  scene.T_vehicle_velo = SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.0, 0.0, 1.73));

  WorldContext w(config, scene);
  const bool highway = config.scenario == Scenario::kHighway, jam = config.scenario == Scenario::kJam;
  w.cruise = config.ego_speed > 0 ? config.ego_speed : (highway ? 22.0 : jam ? 5.0 : 10.0);
  w.moving_target = config.moving >= 0 ? config.moving : (highway ? 18 : jam ? 30 : 14);
  w.parked_target = config.parked >= 0 ? config.parked : (highway ? 0 : jam ? 12 : 40);
  scene.sun = sampleDaylight(config.sky, config.seed);
  scene.camera_effects = sampleCameraEffects(config.camera_effects, config.seed);

  addMaterials(w);
  addStreetMaterials(w);
  buildRoads(w);
  findCrossings(w);
  buildSurface(w);
  buildRoadGeometry(w);
  buildTerrain(w);
  buildDressing(w);
  buildTraffic(w);
  return scene;
}

}  // namespace riw::synth
