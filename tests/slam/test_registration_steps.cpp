// The scan-to-map registration's steps on constructed maps: association to known lines and
// planes, and one problem solved back to a known pose.
#include <riw/slam/lidar/correspondences.hpp>
#include <riw/slam/lidar/registration_problem.hpp>

#include <gtest/gtest.h>

namespace riw::slam::lidar {
namespace {

/// A map whose planar layer is the ground z = 0 (a 0.3 m grid over 10 x 10 m) and whose edge
/// layer is a vertical pole at (3, 2).
LocalMap groundAndPole() {
  std::vector<Eigen::Vector3f> ground, pole;
  for (float x = -5; x <= 5; x += 0.3f)
    for (float y = -5; y <= 5; y += 0.3f) ground.emplace_back(x, y, 0.f);
  for (float z = 0.f; z <= 3.f; z += 0.1f) pole.emplace_back(3.f, 2.f, z);
  LocalMapConfig config;
  config.planes = {1.0, 100, 0.0};
  config.edges = {0.5, 100, 0.0};
  LocalMap map(config);
  map.insert(pole, ground, Eigen::Vector3d::Zero());
  return map;
}

TEST(Association, MatchesPointsToTheGroundPlaneAndThePoleWithinTheGate) {
  const LocalMap map = groundAndPole();
  RegistrationConfig config;
  const SE3 pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, 0, 0));  // sensor 1 m along x
  // Sensor frame: a ground point, one 0.05 m above it, one far outside the map; an edge point
  // beside the pole and one far from it.
  const std::vector<Eigen::Vector3d> planes = {{0.2, 0.1, 0.0}, {-1.0, 1.0, 0.05}, {30, 0, 0}};
  const std::vector<Eigen::Vector3d> edges = {{2.05, 2.0, 1.5}, {-4, -4, 1}};
  const Correspondences c = associate(edges, planes, pose, map, 1.0, config);
  ASSERT_EQ(c.planes.size(), 3u);
  ASSERT_EQ(c.edges.size(), 2u);
  EXPECT_EQ(c.numPlanes(), 2);
  EXPECT_EQ(c.numEdges(), 1);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(std::abs(c.planes[i].normal.z()), 1.0, 1e-9);
    EXPECT_NEAR(c.planes[i].offset, 0.0, 1e-6);
  }
  EXPECT_FALSE(c.planes[2].ok);
  // The line through the pole: both points at x = 3, y = 2, 0.2 m apart along z.
  ASSERT_TRUE(c.edges[0].ok);
  EXPECT_NEAR(c.edges[0].a.x(), 3.0, 1e-5);
  EXPECT_NEAR(c.edges[0].b.y(), 2.0, 1e-5);
  EXPECT_NEAR((c.edges[0].a - c.edges[0].b).norm(), 0.2, 1e-9);
  EXPECT_FALSE(c.edges[1].ok);
  // A gate narrower than the grid's neighbour distances finds nothing.
  EXPECT_EQ(associate(edges, planes, pose, map, 0.05, config).numPlanes(), 0);
}

TEST(RegistrationProblem, RecoversAKnownPoseFromThreePlanesAndALine) {
  // Map: the planes x = 0, y = 0, z = 0 and the line x = 1, y = 1 (along z). Sensor points are
  // chosen on them under the true pose; the solve from identity must land on it.
  const SE3 truth(Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitZ()).toRotationMatrix(), Eigen::Vector3d(0.1, -0.2, 0.05));
  Correspondences c;
  std::vector<Eigen::Vector3d> plane_points, edge_points;
  const Eigen::Vector3d normals[3] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ()};
  for (int axis = 0; axis < 3; ++axis)
    for (int i = 0; i < 20; ++i) {
      Eigen::Vector3d q(1.0 + 0.3 * i, 2.0 - 0.2 * i, 0.5 + 0.1 * (i % 5));
      q[axis] = 0.0;  // on the plane
      plane_points.push_back(truth.inverse() * q);
      c.planes.push_back({true, normals[axis], 0.0});
    }
  for (int i = 0; i < 10; ++i) {
    edge_points.push_back(truth.inverse() * Eigen::Vector3d(1, 1, 0.3 * i));
    c.edges.push_back({true, Eigen::Vector3d(1, 1, 0), Eigen::Vector3d(1, 1, 1)});
  }
  c.planes.push_back({false, Eigen::Vector3d::UnitX(), 5.0});  // an unmatched point adds nothing
  plane_points.emplace_back(9, 9, 9);
  RegistrationProblem problem(SE3(), "none", 0.1);
  problem.addResiduals(edge_points, plane_points, c);
  EXPECT_EQ(problem.numResiduals(), 70);
  EXPECT_LT(problem.countInliers(0.01), 70);  // identity is off by 0.2 m
  const RegistrationProblem::Solution s = problem.solve(20, 1);
  ASSERT_TRUE(s.usable) << s.message;
  EXPECT_LT(s.final_cost, 1e-12);
  const SE3 error = truth.inverse() * problem.pose();
  EXPECT_LT(error.translation().norm(), 1e-6);
  EXPECT_LT(rotationAngle(error.rotation()), 1e-6);
  EXPECT_EQ(problem.countInliers(0.01), 70);
}

}  // namespace
}  // namespace riw::slam::lidar
