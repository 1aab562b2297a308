// The neighbour range image of the motion test: the pixel-window nearest-point search against a
// brute-force search, plane normals of a wall and the rejection of one ring's points, and the
// projective point-to-plane ICP recovering a known motion of the box street from a prediction.
#include <riw/lidar_motion/projective_alignment.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>

#include "slam/box_scene.hpp"

namespace riw::lidar_motion {
namespace {

using slam::box_scene::Box;
using slam::box_scene::castScan;
using slam::box_scene::poseAt;

TEST(NeighbourImage, NearestAroundIsTheNearestStoredPointOfTheWindow) {
  const PointCloud scan = castScan(0.f, slam::box_scene::street());
  const slam::RangeImageGeometry g;
  const NeighbourImage image(scan, g);
  const slam::SphericalRangeImage& ranges = image.ranges();
  // Each pixel stores its nearest return (centimetres; the first of equal ones): emulated here.
  std::map<size_t, std::pair<int, Eigen::Vector3f>> stored;
  for (const Eigen::Vector3f& p : scan.xyz) {
    const auto px = ranges.project(p);
    if (!px) continue;
    const int cm = static_cast<int>(px->range * 100.f + 0.5f);
    const auto [it, fresh] = stored.emplace(ranges.pixelId(px->row, px->col), std::make_pair(cm, p));
    if (!fresh && cm < it->second.first) it->second = {cm, p};
  }
  // Queries 5-10 cm off the scan's points: the answer must be the nearest of the points stored
  // in the 3 x 3 pixels around the query's own pixel (brute force over the stored points).
  size_t checked = 0;
  for (size_t i = 0; i < scan.size(); i += 211) {
    const Eigen::Vector3f q = scan.xyz[i] + Eigen::Vector3f(0.05f, -0.07f, 0.03f);
    const auto qp = ranges.project(q);
    if (!qp) continue;
    float best = std::numeric_limits<float>::infinity();
    for (const auto& [id, entry] : stored) {
      const int row = static_cast<int>(id / static_cast<size_t>(ranges.width()));
      const int dc = std::abs(static_cast<int>(id % static_cast<size_t>(ranges.width())) - qp->col);
      if (std::abs(row - qp->row) > 1 || std::min(dc, ranges.width() - dc) > 1) continue;
      best = std::min(best, (entry.second - q).squaredNorm());
    }
    const int64_t pixel = image.nearestAround(q, 1.0f);
    if (best > 1.0f) {
      EXPECT_LT(pixel, 0);
      continue;
    }
    ASSERT_GE(pixel, 0);
    EXPECT_NEAR((image.pointAt(pixel) - q).squaredNorm(), best, 1e-6f);
    ++checked;
  }
  EXPECT_GT(checked, 100u);
  EXPECT_LT(image.nearestAround(Eigen::Vector3f(0.f, 0.f, 30.f), 1.0f), 0);  // straight up: outside the image
}

TEST(NeighbourImage, AWallHasItsNormalAndOneRingHasNone) {
  const PointCloud scan = castScan(0.f, {Box{{-20.f, 6.f, -2.f}, {20.f, 6.5f, 8.f}}}, false);
  const NeighbourImage image(scan, slam::RangeImageGeometry{});
  // A point of the wall's face (y = 6) ahead-left of the sensor.
  const int64_t pixel = image.nearestAround(Eigen::Vector3f(5.f, 6.f, 0.f), 0.25f);
  ASSERT_GE(pixel, 0);
  const Eigen::Vector3f n = image.normal(pixel, 0.15);
  EXPECT_NEAR(std::abs(n.y()), 1.0f, 1e-3f);
  // One ring of points (an arc 10 m away, a point per 0.2 deg column), 11 of them in a wider
  // window: their PCA plane is the ring's own, so no plane.
  PointCloud ring;
  for (int k = 0; k < 200; ++k) {
    const double az = 0.3 + 0.0035 * k;
    ring.push(Eigen::Vector3f(static_cast<float>(10.0 * std::cos(az)), static_cast<float>(10.0 * std::sin(az)), -1.0f), 0.f);
  }
  ProjectiveAlignmentConfig wide;
  wide.plane_half_cols = 5;
  const NeighbourImage line(ring, slam::RangeImageGeometry{}, wide);
  const int64_t on_ring = line.nearestAround(ring.xyz[100], 0.01f);
  ASSERT_GE(on_ring, 0);
  EXPECT_TRUE(line.normal(on_ring, 0.15).isZero());
}

TEST(ProjectiveAlignment, RecoversAKnownMotionFromAPrediction) {
  const PointCloud scan_t = castScan(0.f, slam::box_scene::street());
  const PointCloud next = castScan(1.2f, slam::box_scene::street());
  const SE3 truth = poseAt(1.2f).inverse() * poseAt(0.f);  // T_next_t: 1.2 m forward
  // A constant-velocity prediction off by 15 cm and 0.5 deg, as the pipeline's can be.
  const SE3 start = SE3(Eigen::Quaterniond(Eigen::AngleAxisd(0.009, Eigen::Vector3d::UnitZ())),
                        Eigen::Vector3d(0.12, -0.09, 0.0)) * truth;
  const ScanAlignmentConfig config;
  const std::vector<Eigen::Vector3f> source = usablePoints(scan_t, config.min_range, config.max_range, config.source_voxel);
  const NeighbourImage image(next, slam::RangeImageGeometry{});
  const ScanAlignment a = alignToImage(source, image, start, config);
  ASSERT_TRUE(a.ok);
  const SE3 error = truth.inverse() * a.T_target_source;
  EXPECT_LT(error.translation().norm(), 0.03);
  EXPECT_LT(so3Log(error.rotation()).norm(), 0.003);
  EXPECT_LE(a.iterations, image.config().max_iterations);
  // Too few points: not ok, the start returned.
  const ScanAlignment none = alignToImage({}, image, start, config);
  EXPECT_FALSE(none.ok);
  EXPECT_LT((none.T_target_source.translation() - start.translation()).norm(), 1e-12);
}

}  // namespace
}  // namespace riw::lidar_motion
