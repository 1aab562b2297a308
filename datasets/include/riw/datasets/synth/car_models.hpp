#pragma once
// Car models of the synthetic world, for domain randomisation: six body types with rounded
// lofted bodies (side profile x tumblehome cross-section), glass, wheels in arches, lights,
// plates, bumpers and mirrors; per-model proportions drawn from a seed; and the paint colour
// and body-type distributions of a European street (many white / black / grey / silver cars,
// some red and blue ones, a few bright colours).
//
// Object frame: x forward, y left, z up, origin on the ground under the centre of the body;
// the tyres touch z = 0. Every model fits the 5.1 m x 2.1 m footprint the traffic planner
// reserves per car. Meshes carry smooth per-vertex normals (Mesh::normals).
#include <riw/datasets/synth/scene.hpp>

#include <Eigen/Core>
#include <cstdint>

namespace riw::synth {

enum class CarBody : uint8_t { kSedan = 0, kHatchback, kEstate, kSuv, kVan, kTruck };
/// Number of body types (CarBody values 0 .. kCarModelCount - 1).
constexpr int kCarModelCount = 6;

/// "sedan", "hatchback", "estate", "suv", "van", "truck" (the Mesh::name of the models).
const char* carBodyName(CarBody body);
/// Styles of a body type: vans 0 panel van (front side windows only) / 1 minibus (windows all
/// along); trucks 0 box truck (white cargo box) / 1 pickup (covered bed); others one style.
int carStyleCount(CarBody body);

/// Scene::materials indices of the car parts.
struct CarMaterials {
  uint16_t paint;      // tintable body paint (SceneObject::tint)
  uint16_t glass;      // windows
  uint16_t tyre;
  uint16_t rim;        // wheel rims (light alloy)
  uint16_t headlight;
  uint16_t taillight;
  uint16_t trim;       // black plastic: bumper valances, grille, sills, wheel houses, bed cover
  uint16_t plate;      // licence plates
  uint16_t cargo;      // box-truck cargo box (not tinted)
};

/// Range of the overall body size of a type (m, mesh bounding box without the mirrors).
struct CarSizeRange {
  float length_min, length_max, width_min, width_max, height_min, height_max;
};
CarSizeRange carSizeRange(CarBody body);

/// One car model: body type, style (see carStyleCount; taken modulo it) and proportions drawn
/// from `seed` within carSizeRange(body) (length, width, height, wheel size, glass lines).
Mesh makeCarModel(CarBody body, int style, uint64_t seed, const CarMaterials& materials);

/// A paint: linear RGB albedo and finish (metallic paints get a tinted, broader highlight).
struct CarPaint {
  Eigen::Vector3f albedo{0.5f, 0.5f, 0.5f};
  bool metallic = false;
  const char* family = "";  // "white", "black", "silver", "grey", "blue", "red", ... (tests, JSON)
};
/// Paint of one car from a hash-like seed: colour-popularity weights of European fleets
/// (achromatic ~3/4, blue and red ~1/5, bright colours a few %), jittered per car.
CarPaint sampleCarPaint(uint64_t seed);
/// Body type of one car from a hash-like seed (hatchbacks and sedans most common, trucks rare).
CarBody sampleCarBody(uint64_t seed);

}  // namespace riw::synth
