// propagateRemovalDown: removals reach the eligible voxels up to max_drop below a removed one,
// in its column (radius 0) or the 3 x 3 columns around it (radius 1), and go no further.
#include <riw/core/error.hpp>
#include <riw/slam/map/removal_propagation.hpp>

#include <gtest/gtest.h>

namespace riw::slam {
namespace {

// Two adjacent columns of 10 voxels (0.1 m) each, z = 0.05 ... 0.95; a third column 0.3 m away.
std::vector<Eigen::Vector3f> columns() {
  std::vector<Eigen::Vector3f> pts;
  for (float x : {0.05f, 0.15f, 0.45f})
    for (int k = 0; k < 10; ++k) pts.emplace_back(x, 0.05f, 0.05f + 0.1f * static_cast<float>(k));
  return pts;
}

TEST(RemovalPropagation, SameColumnDownToMaxDrop) {
  const std::vector<Eigen::Vector3f> pts = columns();
  std::vector<uint8_t> eligible(pts.size(), 1), removed(pts.size(), 0);
  eligible[0] = 0;  // the road voxel of column 1
  removed[5] = 1;   // z = 0.55 in column 1
  EXPECT_EQ(propagateRemovalDown(pts, eligible, removed, {0.1, 0.3, 0}), 3u);  // z = 0.45, 0.35, 0.25
  for (size_t i = 0; i < pts.size(); ++i) EXPECT_EQ(removed[i], i >= 2 && i <= 5 ? 1 : 0) << i;
  // A second pass seeds from the new removals too: down to z = 0.15, never the road voxel.
  EXPECT_EQ(propagateRemovalDown(pts, eligible, removed, {0.1, 0.3, 0}), 1u);
  EXPECT_EQ(removed[0], 0);
  EXPECT_EQ(removed[1], 1);
}

TEST(RemovalPropagation, NeighbourColumnsWithRadiusOne) {
  const std::vector<Eigen::Vector3f> pts = columns();
  std::vector<uint8_t> eligible(pts.size(), 1), removed(pts.size(), 0);
  removed[5] = 1;
  // Column 2 (adjacent): z = 0.55 ... 0.35 (dz 0..2); column 3 (3 cells away) untouched.
  EXPECT_EQ(propagateRemovalDown(pts, eligible, removed, {0.1, 0.2, 1}), 2u + 3u);
  for (size_t i = 10; i < 20; ++i) EXPECT_EQ(removed[i], i >= 13 && i <= 15 ? 1 : 0) << i;
  for (size_t i = 20; i < 30; ++i) EXPECT_EQ(removed[i], 0) << i;
  std::vector<uint8_t> wrong(3);
  EXPECT_THROW(propagateRemovalDown(pts, wrong, removed, {}), Error);
}

}  // namespace
}  // namespace riw::slam
