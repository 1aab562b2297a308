// MapGroundHeight: the local minimum-height grid of a map; a wheel 0.15 m above a flat road is
// 0.15 m above the ground, a car roof next to the road gets the road's height from its
// neighbour cells, a roof with no road within the window counts as ground.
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

}  // namespace
}  // namespace riw::slam
