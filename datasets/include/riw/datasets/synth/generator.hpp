#pragma once
// Procedural generation of a synth::Scene: road network, buildings, vegetation, poles, parked
// and moving cars and the ego trajectory, all from one seed (same config -> same scene).
#include <riw/datasets/synth/camera_effects.hpp>
#include <riw/datasets/synth/scene.hpp>
#include <riw/datasets/synth/sky.hpp>

#include <cstdint>
#include <string>

namespace riw {
class ConfigReader;
}

namespace riw::synth {

enum class Scenario { kUrban, kHighway, kJam };
/// "urban" | "highway" | "jam" (throws riw::Error otherwise).
Scenario parseScenario(const std::string& name);
std::string scenarioName(Scenario s);

/// Everything the generator needs; one struct with defaults (YAML section "scene").
struct ScenarioConfig {
  Scenario scenario = Scenario::kUrban;
  uint64_t seed = 1;           // all randomness derives from this
  size_t frames = 100;         // frames to simulate at frame_rate
  double frame_rate = 10.0;    // Hz
  int moving = -1;             // moving cars; -1 -> scenario default (urban 14, highway 18, jam 30)
  int parked = -1;             // parked cars; -1 -> scenario default (urban 40, highway 0, jam 12)
  double ego_speed = -1;       // cruise speed m/s; -1 -> scenario default (urban 10, highway 22, jam 6)
  double building_density = 1; // scales the number of buildings / trees / poles
  int image_width = 1241;      // image_2 size written into Scene
  int image_height = 376;
  // The ground and the street furniture (real scans are not a flat plane with boxes on it):
  double max_grade = 0.04;       // steepest slope of the hills all roads follow (0 = flat)
  double grade_wavelength = 350; // m, mean wavelength of those hills
  double camber = 0.02;          // cross-fall of the carriageways from the crown
  double road_roughness = 0.03;  // m, amplitude of the road surface micro-relief (1-2 m)
  double terrain_relief = 0.08;  // m, amplitude of the grass relief
  double kerb_height = 0.13;     // m, kerb face between road and sidewalk (+-0.02 per road)
  double clutter_density = 1.0;  // scales bins, bollards, signs, walls, hedges, bushes (0 = none)
  SkyConfig sky;                      // the scene's daylight draw (YAML "scene.sky")
  CameraEffectsConfig camera_effects; // the scene's camera draw (YAML "scene.camera_effects")

  /// Reads the keys of a "scene" section (scenario, seed, frames, moving, parked, speed, ...,
  /// max_grade, grade_wavelength, camber, road_roughness, terrain_relief, kerb_height,
  /// clutter_density).
  void read(ConfigReader& section);
};

/// Builds the world. Deterministic in the config.
Scene generateScene(const ScenarioConfig& config);

}  // namespace riw::synth
