// MapGroundHeight: the local ground of a map; a wheel 0.15 m above a flat road is 0.15 m above
// the ground, a car roof next to the road gets the road's height from its neighbour cells, a
// roof with no road within the window counts as ground; on a sloped, cambered road the plane
// puts the road at 0 where the window's minimum puts it 5 cm up, and a car's underside is not
// taken for the road.
#include <riw/core/error.hpp>
#include <riw/slam/map/map_ground_height.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace riw::slam {
namespace {

std::vector<Eigen::Vector3f> road(float x0, float x1, float z) {
  std::vector<Eigen::Vector3f> pts;
  for (float x = x0 + 0.05f; x < x1; x += 0.1f)
    for (float y = 0.05f; y < 2.f; y += 0.1f) pts.emplace_back(x, y, z);
  return pts;
}

TEST(MapGroundHeight, HeightAboveTheLocalMinimum) {
  std::vector<Eigen::Vector3f> pts = road(0.f, 4.f, 0.f);  // cells x 0..7 (0.5 m), y 0..3
  pts.emplace_back(1.2f, 1.2f, 0.15f);                     // wheel
  pts.emplace_back(1.3f, 1.2f, 0.05f);                     // road noise
  pts.emplace_back(5.2f, 1.2f, 1.5f);                      // roof, cell x = 10: 3 cells from the road
  pts.emplace_back(4.2f, 1.2f, 1.6f);                      // roof, cell x = 8: next to the road
  const MapGroundHeight ground(pts, 0.5, 2);
  EXPECT_FLOAT_EQ(ground.heightAbove(pts[0]), 0.f);
  EXPECT_FLOAT_EQ(ground.heightAbove({1.2f, 1.2f, 0.15f}), 0.15f);
  EXPECT_FLOAT_EQ(ground.heightAbove({4.2f, 1.2f, 1.6f}), 1.6f);  // road cells 7 and 6 in the window
  EXPECT_FLOAT_EQ(ground.heightAbove({5.2f, 1.2f, 1.5f}), 0.f);   // its own lowest point
  EXPECT_TRUE(std::isinf(ground.heightAbove({20.f, 0.f, 0.f})));  // no map there
  size_t low = 0;
  for (const Eigen::Vector3f& p : pts) low += ground.heightAbove(p) < 0.08f;
  // The road, its 5 cm noise and the far roof (no road within its window), not the wheel or
  // the roof next to the road.
  EXPECT_EQ(low, 40u * 20u + 2u);
  EXPECT_THROW(MapGroundHeight(pts, 0.0, 1), Error);
}

TEST(MapGroundHeight, WindowZeroUsesTheCellItself) {
  std::vector<Eigen::Vector3f> pts = road(0.f, 1.f, -1.f);
  pts.emplace_back(1.2f, 0.2f, 0.3f);  // cell x = 2, alone
  const MapGroundHeight own(pts, 0.5, 0), wide(pts, 0.5, 1);
  EXPECT_FLOAT_EQ(own.heightAbove(pts.back()), 0.f);
  EXPECT_NEAR(wide.heightAbove(pts.back()), 1.3f, 1e-6f);
}

/// Road z = grade x + cross y (grade and camber), 0.1 m points over [0, 6) x [0, 4).
std::vector<Eigen::Vector3f> slopedRoad(float grade, float cross) {
  std::vector<Eigen::Vector3f> pts;
  for (float x = 0.05f; x < 6.f; x += 0.1f)
    for (float y = 0.05f; y < 4.f; y += 0.1f) pts.emplace_back(x, y, grade * x + cross * y);
  return pts;
}

TEST(MapGroundHeight, APlaneFollowsGradeAndCamber) {
  const std::vector<Eigen::Vector3f> pts = slopedRoad(0.04f, 0.02f);
  const MapGroundHeight plane(pts, 0.5, 2), minimum(pts, 0.5, 2, GroundPlaneParams{false});
  const auto z = [](float x, float y) { return 0.04f * x + 0.02f * y; };
  const Eigen::Vector3f road(3.05f, 2.05f, z(3.05f, 2.05f)), wheel(3.05f, 2.05f, z(3.05f, 2.05f) + 0.15f);
  EXPECT_NEAR(plane.heightAbove(road), 0.f, 0.005f);
  EXPECT_NEAR(plane.heightAbove(wheel), 0.15f, 0.005f);
  // The window's minimum, 2 cells down the grade and across the camber (0.04 * 1.0 + 0.02 * 1.0
  // plus the cells' 0.05 m offset of lowest points): the road reads 6 cm above the ground, more
  // than the 5 cm strict-ground height.
  EXPECT_NEAR(minimum.heightAbove(road), 0.06f, 0.005f);
  size_t strict = 0;
  for (const Eigen::Vector3f& p : pts) strict += std::abs(plane.heightAbove(p)) < 0.05f;
  EXPECT_EQ(strict, pts.size());  // every road point, at the map's edges too
}

TEST(MapGroundHeight, ACarsUndersideIsNotTheRoad) {
  // Flat road with a 1.5 x 1 m footprint where only the car's underside (0.2 m) was measured.
  std::vector<Eigen::Vector3f> pts;
  for (const Eigen::Vector3f& p : slopedRoad(0.f, 0.f)) {
    const bool under_car = p.x() > 2.5f && p.x() < 4.f && p.y() > 1.5f && p.y() < 2.5f;
    pts.emplace_back(p.x(), p.y(), under_car ? 0.2f : 0.f);
  }
  const MapGroundHeight ground(pts, 0.5, 2);
  EXPECT_NEAR(ground.heightAbove({3.25f, 2.05f, 0.2f}), 0.2f, 0.01f);
  EXPECT_NEAR(ground.heightAbove({1.05f, 1.05f, 0.f}), 0.f, 0.01f);
  // A too steep "plane" (a wall's foot) falls back to the window's minimum.
  std::vector<Eigen::Vector3f> steep = slopedRoad(0.5f, 0.f);
  const MapGroundHeight wall(steep, 0.5, 2);
  EXPECT_NEAR(wall.heightAbove({3.05f, 2.05f, 0.5f * 3.05f}), 0.5f * 1.0f, 0.005f);
}

}  // namespace
}  // namespace riw::slam
