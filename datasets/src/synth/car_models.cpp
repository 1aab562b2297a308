// The six body types as reference side profiles (x from the rear end to the front end, m),
// scaled per model to a length / width / height drawn in the type's range; the parts that are
// not lofted (wheels, lights, plates, grille, mirrors, truck chassis); the paint and body-type
// distributions.
#include <riw/datasets/synth/car_models.hpp>

#include <algorithm>
#include <cmath>

#include "car_body.hpp"
#include "random.hpp"

namespace riw::synth {
namespace {

/// A body type at its reference size, and the size range its models are drawn from.
struct Template {
  float length, width, height;                     // reference size of the profiles below
  CarSizeRange range;
  float clearance;
  std::vector<ProfilePoint> top, shoulder, floor;  // floor empty: derived from the clearance
  std::vector<ProfilePoint> half_width;            // empty: width / 2 everywhere
  float tumblehome;
  std::vector<Interval> side_glass;
  Interval windscreen, rear_window, bed_cover, cargo_box;
  float cladding = 0.0f;
  float front_axle, rear_axle, wheel_radius, wheel_width;
  float front_round, front_inset, rear_round, rear_inset, edge_round = 0.08f;
  std::vector<float> creases;
  float headlight_height = 0.16f;
  bool tall_rear = false;  // van: rear window and upright lamps on the rear cap
  bool box_rear = false;   // box truck: lamps on a bumper bar under the box
};

Template sedan() {
  Template t{};
  t.length = 4.70f, t.width = 1.80f, t.height = 1.45f;
  t.range = {4.45f, 4.90f, 1.74f, 1.86f, 1.40f, 1.50f};
  t.clearance = 0.15f;
  t.top = {{-2.35f, 0.88f}, {-2.28f, 0.99f, 0.05f}, {-1.80f, 1.03f, 0.15f}, {-1.42f, 1.07f, 0.12f}, {-0.85f, 1.43f, 0.25f},
           {0.35f, 1.45f, 0.30f}, {1.22f, 0.99f, 0.15f}, {2.02f, 0.86f, 0.20f}, {2.35f, 0.72f}};
  t.shoulder = {{-2.35f, 0.86f}, {-2.20f, 0.95f, 0.10f}, {-1.42f, 0.98f, 0.20f}, {1.22f, 0.92f, 0.20f},
                {2.02f, 0.84f, 0.20f}, {2.35f, 0.70f}};
  t.tumblehome = 0.32f;
  t.side_glass = {{-1.05f, -0.03f}, {0.07f, 1.18f}};
  t.windscreen = {0.40f, 1.17f};
  t.rear_window = {-1.38f, -0.90f};
  t.front_axle = 1.40f, t.rear_axle = -1.35f, t.wheel_radius = 0.315f, t.wheel_width = 0.21f;
  t.front_round = 0.40f, t.front_inset = 0.16f, t.rear_round = 0.32f, t.rear_inset = 0.12f;
  return t;
}

Template hatchback() {
  Template t{};
  t.length = 4.10f, t.width = 1.76f, t.height = 1.48f;
  t.range = {3.75f, 4.30f, 1.66f, 1.80f, 1.42f, 1.55f};
  t.clearance = 0.15f;
  t.top = {{-2.05f, 0.94f}, {-2.00f, 1.04f, 0.04f}, {-1.74f, 1.45f, 0.12f}, {0.25f, 1.48f, 0.30f},
           {1.02f, 0.99f, 0.15f}, {1.72f, 0.87f, 0.20f}, {2.05f, 0.73f}};
  t.shoulder = {{-2.05f, 0.92f}, {-1.95f, 0.99f, 0.05f}, {1.02f, 0.93f, 0.20f}, {1.72f, 0.85f, 0.20f}, {2.05f, 0.71f}};
  t.tumblehome = 0.30f;
  t.side_glass = {{-1.52f, -0.06f}, {0.04f, 0.99f}};
  t.windscreen = {0.30f, 0.98f};
  t.rear_window = {-1.97f, -1.77f};
  t.front_axle = 1.20f, t.rear_axle = -1.35f, t.wheel_radius = 0.305f, t.wheel_width = 0.195f;
  t.front_round = 0.38f, t.front_inset = 0.15f, t.rear_round = 0.25f, t.rear_inset = 0.10f;
  return t;
}

Template estate() {
  Template t{};
  t.length = 4.75f, t.width = 1.82f, t.height = 1.50f;
  t.range = {4.55f, 4.90f, 1.76f, 1.86f, 1.44f, 1.55f};
  t.clearance = 0.15f;
  t.top = {{-2.375f, 0.95f}, {-2.33f, 1.06f, 0.04f}, {-2.10f, 1.46f, 0.12f}, {0.40f, 1.50f, 0.30f},
           {1.30f, 0.99f, 0.15f}, {2.08f, 0.87f, 0.20f}, {2.375f, 0.73f}};
  t.shoulder = {{-2.375f, 0.93f}, {-2.25f, 1.00f, 0.08f}, {1.30f, 0.93f, 0.20f}, {2.08f, 0.85f, 0.20f}, {2.375f, 0.71f}};
  t.tumblehome = 0.30f;
  t.side_glass = {{-2.02f, -1.38f}, {-1.26f, 0.03f}, {0.13f, 1.26f}};
  t.windscreen = {0.45f, 1.25f};
  t.rear_window = {-2.30f, -2.13f};
  t.front_axle = 1.42f, t.rear_axle = -1.38f, t.wheel_radius = 0.32f, t.wheel_width = 0.215f;
  t.front_round = 0.40f, t.front_inset = 0.16f, t.rear_round = 0.28f, t.rear_inset = 0.10f;
  return t;
}

Template suv() {
  Template t{};
  t.length = 4.60f, t.width = 1.88f, t.height = 1.72f;
  t.range = {4.35f, 4.85f, 1.80f, 1.95f, 1.62f, 1.80f};
  t.clearance = 0.21f;
  t.top = {{-2.30f, 1.05f}, {-2.26f, 1.16f, 0.04f}, {-2.10f, 1.67f, 0.12f}, {0.35f, 1.72f, 0.30f},
           {1.20f, 1.17f, 0.15f}, {1.95f, 1.06f, 0.20f}, {2.30f, 0.90f}};
  t.shoulder = {{-2.30f, 1.03f}, {-2.18f, 1.12f, 0.08f}, {1.20f, 1.11f, 0.20f}, {1.95f, 1.04f, 0.20f}, {2.30f, 0.88f}};
  t.tumblehome = 0.28f;
  t.side_glass = {{-1.98f, -1.26f}, {-1.14f, 0.0f}, {0.10f, 1.16f}};
  t.windscreen = {0.40f, 1.15f};
  t.rear_window = {-2.24f, -2.13f};
  t.cladding = 0.48f;
  t.front_axle = 1.38f, t.rear_axle = -1.32f, t.wheel_radius = 0.36f, t.wheel_width = 0.23f;
  t.front_round = 0.42f, t.front_inset = 0.16f, t.rear_round = 0.30f, t.rear_inset = 0.12f;
  t.headlight_height = 0.18f;
  return t;
}

Template van(int style) {
  Template t{};
  t.length = 4.95f, t.width = 1.92f, t.height = 1.95f;
  t.range = {4.75f, 5.08f, 1.88f, 2.00f, 1.85f, 2.05f};
  t.clearance = 0.18f;
  t.top = {{-2.475f, 1.80f}, {-2.42f, 1.93f, 0.05f}, {1.15f, 1.95f, 0.25f}, {1.98f, 1.14f, 0.15f},
           {2.28f, 1.02f, 0.12f}, {2.475f, 0.84f}};
  t.shoulder = {{-2.475f, 1.06f}, {1.98f, 1.08f, 0.20f}, {2.28f, 1.00f, 0.12f}, {2.475f, 0.82f}};
  t.tumblehome = 0.08f;
  if (style == 1) t.side_glass = {{-2.20f, -1.30f}, {-1.18f, -0.20f}, {-0.08f, 0.62f}, {0.72f, 1.95f}};
  else t.side_glass = {{0.72f, 1.95f}};
  t.windscreen = {1.20f, 1.95f};
  t.front_axle = 1.52f, t.rear_axle = -1.48f, t.wheel_radius = 0.335f, t.wheel_width = 0.215f;
  t.front_round = 0.45f, t.front_inset = 0.15f, t.rear_round = 0.20f, t.rear_inset = 0.08f;
  t.headlight_height = 0.19f;
  t.tall_rear = true;
  return t;
}

Template truck(int style) {
  Template t{};
  if (style == 0) {  // box truck: cab with a wider, taller cargo box on a high floor
    t.length = 5.10f, t.width = 2.00f, t.height = 2.45f;
    t.range = {4.90f, 5.08f, 1.94f, 2.00f, 2.35f, 2.60f};
    t.clearance = 0.30f;
    t.half_width = {{-2.55f, 1.00f}, {-0.36f, 1.00f}, {-0.32f, 0.95f}, {2.55f, 0.95f}};
    t.top = {{-2.55f, 2.40f}, {-2.50f, 2.45f, 0.03f}, {-0.36f, 2.45f}, {-0.32f, 2.05f}, {1.25f, 2.05f, 0.20f},
             {2.02f, 1.16f, 0.15f}, {2.32f, 1.04f, 0.12f}, {2.55f, 0.86f}};
    t.shoulder = {{-2.55f, 2.38f}, {-0.36f, 2.40f}, {-0.32f, 1.12f}, {2.02f, 1.10f, 0.20f}, {2.32f, 1.02f, 0.12f},
                  {2.55f, 0.84f}};
    t.floor = {{-2.55f, 0.98f}, {-0.36f, 0.98f}, {-0.32f, 0.36f}, {0.9f, 0.30f, 0.3f}, {2.2f, 0.30f, 0.2f}, {2.55f, 0.42f}};
    t.tumblehome = 0.06f;
    t.side_glass = {{0.55f, 2.0f}};
    t.windscreen = {1.30f, 1.98f};
    t.cargo_box = {-3.0f, -0.34f};
    t.front_axle = 1.62f, t.rear_axle = -1.38f, t.wheel_radius = 0.35f, t.wheel_width = 0.215f;
    t.front_round = 0.35f, t.front_inset = 0.12f, t.rear_round = 0.05f, t.rear_inset = 0.02f, t.edge_round = 0.04f;
    t.creases = {-0.36f, -0.32f};
    t.headlight_height = 0.19f;
    t.box_rear = true;
    return t;
  }
  // Pickup: cab and a covered bed.
  t.length = 5.10f, t.width = 1.86f, t.height = 1.80f;
  t.range = {4.90f, 5.08f, 1.80f, 1.92f, 1.74f, 1.88f};
  t.clearance = 0.22f;
  t.top = {{-2.55f, 1.06f}, {-2.50f, 1.10f, 0.03f}, {-0.62f, 1.11f}, {-0.58f, 1.76f}, {-0.50f, 1.79f, 0.04f},
           {0.45f, 1.80f, 0.25f}, {1.28f, 1.20f, 0.15f}, {2.10f, 1.08f, 0.20f}, {2.55f, 0.90f}};
  t.shoulder = {{-2.55f, 1.04f}, {-2.45f, 1.07f, 0.05f}, {-0.62f, 1.08f}, {-0.58f, 1.10f}, {1.28f, 1.10f, 0.20f},
                {2.10f, 1.05f, 0.20f}, {2.55f, 0.88f}};
  t.floor = {{-2.55f, 0.45f}, {-1.9f, 0.24f, 0.3f}, {1.9f, 0.24f, 0.3f}, {2.55f, 0.42f}};
  t.tumblehome = 0.20f;
  t.side_glass = {{-0.50f, 0.34f}, {0.44f, 1.24f}};
  t.windscreen = {0.50f, 1.24f};
  t.rear_window = {-0.615f, -0.585f};
  t.bed_cover = {-3.0f, -0.62f};
  t.front_axle = 1.60f, t.rear_axle = -1.40f, t.wheel_radius = 0.37f, t.wheel_width = 0.235f;
  t.front_round = 0.40f, t.front_inset = 0.14f, t.rear_round = 0.12f, t.rear_inset = 0.05f;
  t.creases = {-0.62f, -0.58f};
  t.headlight_height = 0.18f;
  return t;
}

Template bodyTemplate(CarBody body, int style) {
  switch (body) {
    case CarBody::kSedan: return sedan();
    case CarBody::kHatchback: return hatchback();
    case CarBody::kEstate: return estate();
    case CarBody::kSuv: return suv();
    case CarBody::kVan: return van(style);
    case CarBody::kTruck: return truck(style);
  }
  return sedan();
}

/// The body spec of a template scaled to the drawn size (x by length, y by width, z by height).
CarBodySpec scaledSpec(const Template& t, float sx, float sy, float sz, float wheel_scale) {
  auto profile = [&](const std::vector<ProfilePoint>& in, float sv) {
    std::vector<ProfilePoint> out;
    for (const ProfilePoint& p : in) out.push_back({p.x * sx, p.z * sv, p.radius * sx});
    return RoundedProfile(out);
  };
  auto interval = [&](const Interval& i) { return Interval{i.x0 * sx, i.x1 * sx}; };
  const float hl = 0.5f * t.length, c = t.clearance;
  CarBodySpec s;
  s.length = t.length * sx;
  s.half_width = t.half_width.empty() ? profile({{-hl, 0.5f * t.width}, {hl, 0.5f * t.width}}, sy) : profile(t.half_width, sy);
  s.top = profile(t.top, sz);
  s.shoulder = profile(t.shoulder, sz);
  // Underbody: the clearance between the axles, bumpers rising towards the ends.
  s.floor = t.floor.empty() ? profile({{-hl, c + 0.12f}, {t.rear_axle - 0.25f, c, 0.25f}, {t.front_axle + 0.25f, c, 0.25f},
                                       {hl, c + 0.10f}},
                                      sz)
                            : profile(t.floor, sz);
  s.tumblehome = t.tumblehome;
  for (const Interval& i : t.side_glass) s.side_glass.push_back(interval(i));
  s.windscreen = interval(t.windscreen);
  s.rear_window = interval(t.rear_window);
  s.bed_cover = interval(t.bed_cover);
  s.cargo_box = interval(t.cargo_box);
  s.cladding = t.cladding * sz;
  s.front_round = t.front_round * sx, s.front_inset = t.front_inset * sy;
  s.rear_round = t.rear_round * sx, s.rear_inset = t.rear_inset * sy;
  s.edge_round = t.edge_round;
  for (float x : t.creases) s.creases.push_back(x * sx);
  const float r = t.wheel_radius * wheel_scale;
  s.wheels = {{t.front_axle * sx, r, t.wheel_width}, {t.rear_axle * sx, r, t.wheel_width}};
  return s;
}

/// A thin panel on an end cap at x = face (dir +1 front, -1 rear): lamps, plates, grille.
void capPanel(MeshBuilder& b, float face, float dir, float y0, float y1, float z0, float z1, uint16_t material) {
  const float out = 0.008f, in = 0.02f;  // proud of the cap / sunk into the body
  b.box({face + dir * 0.5f * (out - in), 0.5f * (y0 + y1), 0.5f * (z0 + z1)}, {0.5f * (out + in), 0.5f * (y1 - y0), 0.5f * (z1 - z0)},
        0.0f, material);
}
void mirroredCapPanel(MeshBuilder& b, float face, float dir, float y0, float y1, float z0, float z1, uint16_t material) {
  capPanel(b, face, dir, y0, y1, z0, z1, material);
  capPanel(b, face, dir, -y1, -y0, z0, z1, material);
}

void addFront(MeshBuilder& b, const CarBodySpec& s, const Template& t, float sy, const CarMaterials& m) {
  const float x = 0.5f * s.length;
  const Section f = sectionAt(s, x);
  const float hw = f.half_width, lamp_w = 0.34f * sy;
  const float z1 = f.shoulder - 0.015f, z0 = z1 - t.headlight_height;
  mirroredCapPanel(b, x, 1, hw - 0.05f - lamp_w, hw - 0.05f, z0, z1, m.headlight);
  const float grille = hw - 0.08f - lamp_w;
  capPanel(b, x, 1, -grille, grille, z0 + 0.01f, z1 - 0.02f, m.trim);
  const float plate_z = std::max(f.floor + 0.085f, 0.5f * (f.floor + z0));
  capPanel(b, x, 1, -0.26f, 0.26f, plate_z - 0.055f, plate_z + 0.055f, m.plate);
}

void addRear(MeshBuilder& b, const CarBodySpec& s, const Template& t, float sy, const CarMaterials& m) {
  const float x = -0.5f * s.length;
  const Section r = sectionAt(s, x);
  const float hw = r.half_width;
  if (t.box_rear) {  // bumper bar under the cargo box, lamps and plate on it
    const float z0 = 0.42f, z1 = 0.58f;
    b.box({x + 0.07f, 0.0f, 0.5f * (z0 + z1)}, {0.05f, hw - 0.08f, 0.5f * (z1 - z0)}, 0.0f, m.trim);
    mirroredCapPanel(b, x + 0.02f, -1, hw - 0.38f, hw - 0.12f, z0 + 0.02f, z1 - 0.02f, m.taillight);
    capPanel(b, x + 0.02f, -1, -0.26f, 0.26f, z0 + 0.025f, z1 - 0.025f, m.plate);
    return;
  }
  if (t.tall_rear) {  // van: upright lamps at the corners, rear window in the upper doors
    mirroredCapPanel(b, x, -1, hw - 0.19f, hw - 0.04f, r.shoulder - 0.40f, r.shoulder + 0.08f, m.taillight);
    const float w0 = r.shoulder + 0.12f, w1 = r.top - 0.15f;
    const float wy = hw - 0.02f - r.tumblehome * (w1 - r.shoulder) - 0.12f;
    if (w1 > w0 + 0.1f) capPanel(b, x, -1, -wy, wy, w0, w1, m.glass);
  } else {
    const float lamp_w = 0.30f * sy, z1 = r.shoulder - 0.03f;
    mirroredCapPanel(b, x, -1, hw - 0.04f - lamp_w, hw - 0.04f, z1 - 0.15f, z1, m.taillight);
  }
  const float plate_z = std::max(r.floor + 0.2f, 0.5f * (r.floor + r.shoulder) - 0.05f);
  capPanel(b, x, -1, -0.26f, 0.26f, plate_z - 0.055f, plate_z + 0.055f, m.plate);
}

void addMirrors(MeshBuilder& b, const CarBodySpec& s, const CarMaterials& m) {
  const float x = s.windscreen.x0 + 0.10f;
  const Section sec = sectionAt(s, x);
  // The traffic planner reserves 2.1 m of width per car: mirrors stay inside it.
  const float y_out = std::min(sec.half_width + 0.15f, 1.04f), y_in = sec.half_width - 0.10f;
  const float z0 = sec.shoulder + 0.05f;
  for (float side : {-1.0f, 1.0f})
    b.box({x, side * 0.5f * (y_in + y_out), z0 + 0.07f}, {0.06f, 0.5f * (y_out - y_in), 0.07f}, 0.0f, m.paint);
}

void addChassis(MeshBuilder& b, const CarBodySpec& s, const CarMaterials& m) {
  // Frame rails under the cargo box, between the rear bumper bar and the cab.
  const float x0 = -0.5f * s.length + 0.10f, x1 = s.cargo_box.x1 - 0.05f;  // x0 inside the bar
  const float z1 = s.floor.at(0.5f * (x0 + x1)) + 0.03f, z0 = 0.45f;
  b.box({0.5f * (x0 + x1), 0.0f, 0.5f * (z0 + z1)}, {0.5f * (x1 - x0), 0.42f, 0.5f * (z1 - z0)}, 0.0f, m.trim);
}

struct PaintFamily {
  const char* name;
  float weight;
  float r, g, b;
  float metallic_share;
  float brightness_jitter;  // sigma of log brightness
};

// Colour shares of the European car fleet (white, black, grey and silver about three quarters,
// blue and red most of the rest, bright colours a few per cent); linear-RGB albedos.
constexpr PaintFamily kPaints[] = {
    {"white", 0.15f, 0.70f, 0.70f, 0.68f, 0.15f, 0.04f},     {"black", 0.21f, 0.022f, 0.022f, 0.025f, 0.5f, 0.2f},
    {"silver", 0.16f, 0.48f, 0.49f, 0.50f, 1.0f, 0.08f},     {"dark grey", 0.12f, 0.09f, 0.095f, 0.10f, 0.85f, 0.15f},
    {"grey", 0.08f, 0.22f, 0.225f, 0.23f, 0.7f, 0.1f},       {"dark blue", 0.06f, 0.025f, 0.04f, 0.11f, 0.7f, 0.2f},
    {"blue", 0.04f, 0.06f, 0.15f, 0.40f, 0.6f, 0.15f},       {"red", 0.06f, 0.42f, 0.03f, 0.025f, 0.35f, 0.12f},
    {"dark red", 0.03f, 0.15f, 0.015f, 0.02f, 0.6f, 0.15f},  {"green", 0.025f, 0.035f, 0.09f, 0.045f, 0.6f, 0.2f},
    {"beige", 0.02f, 0.40f, 0.33f, 0.22f, 0.4f, 0.1f},       {"brown", 0.015f, 0.10f, 0.055f, 0.03f, 0.6f, 0.15f},
    {"yellow", 0.008f, 0.75f, 0.55f, 0.04f, 0.1f, 0.08f},    {"orange", 0.007f, 0.70f, 0.22f, 0.02f, 0.2f, 0.08f},
    {"light blue", 0.008f, 0.20f, 0.40f, 0.60f, 0.5f, 0.1f}, {"bright green", 0.004f, 0.18f, 0.50f, 0.04f, 0.3f, 0.1f},
    {"purple", 0.003f, 0.12f, 0.03f, 0.18f, 0.7f, 0.15f},
};

// Body-type shares of a city street (hatchbacks and sedans most common).
constexpr float kBodyShares[kCarModelCount] = {0.24f, 0.27f, 0.17f, 0.14f, 0.10f, 0.08f};

}  // namespace

const char* carBodyName(CarBody body) {
  switch (body) {
    case CarBody::kSedan: return "sedan";
    case CarBody::kHatchback: return "hatchback";
    case CarBody::kEstate: return "estate";
    case CarBody::kSuv: return "suv";
    case CarBody::kVan: return "van";
    case CarBody::kTruck: return "truck";
  }
  return "car";
}

int carStyleCount(CarBody body) { return body == CarBody::kVan || body == CarBody::kTruck ? 2 : 1; }

CarSizeRange carSizeRange(CarBody body) {
  CarSizeRange r = bodyTemplate(body, 0).range;
  for (int style = 1; style < carStyleCount(body); ++style) {
    const CarSizeRange o = bodyTemplate(body, style).range;
    r = {std::min(r.length_min, o.length_min), std::max(r.length_max, o.length_max), std::min(r.width_min, o.width_min),
         std::max(r.width_max, o.width_max),   std::min(r.height_min, o.height_min), std::max(r.height_max, o.height_max)};
  }
  return r;
}

Mesh makeCarModel(CarBody body, int style, uint64_t seed, const CarMaterials& materials) {
  style = ((style % carStyleCount(body)) + carStyleCount(body)) % carStyleCount(body);
  const Template t = bodyTemplate(body, style);
  Rng rng(hash3(seed, 0xCA5B0D1Eull, static_cast<uint64_t>(body) * 4 + static_cast<uint64_t>(style)));
  const float length = static_cast<float>(rng.uniform(t.range.length_min, t.range.length_max));
  const float width = static_cast<float>(rng.uniform(t.range.width_min, t.range.width_max));
  const float height = static_cast<float>(rng.uniform(t.range.height_min, t.range.height_max));
  const float sx = length / t.length, sy = width / t.width, sz = height / t.height;
  const CarBodySpec spec = scaledSpec(t, sx, sy, sz, static_cast<float>(rng.uniform(0.95, 1.05)));
  Mesh mesh;
  mesh.name = carBodyName(body);
  MeshBuilder b(mesh);
  addLoftedBody(b, spec, materials);
  for (const WheelSpec& w : spec.wheels) {
    const float y = spec.half_width.at(w.x) - 0.03f - 0.5f * w.width;  // outer face just inside the body side
    for (float side : {-1.0f, 1.0f}) addWheel(b, {w.x, side * y, w.radius}, side, w.radius, w.width, materials);
  }
  addFront(b, spec, t, sy, materials);
  addRear(b, spec, t, sy, materials);
  addMirrors(b, spec, materials);
  if (t.box_rear) addChassis(b, spec, materials);
  computeVertexNormals(mesh);
  finalizeBounds(mesh);
  return mesh;
}

CarPaint sampleCarPaint(uint64_t seed) {
  Rng rng(hashCombine(seed, 0x9A1A7ull));
  double u = rng.uniform();
  const PaintFamily* f = &kPaints[0];
  for (const PaintFamily& p : kPaints) {
    f = &p;
    if (u < p.weight) break;
    u -= p.weight;
  }
  CarPaint paint;
  paint.family = f->name;
  paint.metallic = rng.chance(f->metallic_share);
  // Per-car variation: brightness (log-normal) and a small hue shift per channel.
  const float gain = std::exp(f->brightness_jitter * static_cast<float>(rng.normal()));
  const Eigen::Vector3f base(f->r, f->g, f->b);
  for (int c = 0; c < 3; ++c)
    paint.albedo[c] = std::clamp(base[c] * gain * (1.0f + 0.04f * static_cast<float>(rng.normal())), 0.005f, 0.9f);
  return paint;
}

CarBody sampleCarBody(uint64_t seed) {
  Rng rng(hashCombine(seed, 0xB0D7ull));
  double u = rng.uniform();
  for (int k = 0; k < kCarModelCount; ++k) {
    if (u < kBodyShares[k]) return static_cast<CarBody>(k);
    u -= kBodyShares[k];
  }
  return CarBody::kTruck;
}

}  // namespace riw::synth
