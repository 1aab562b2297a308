// DynamicFilter: the mask step removes exactly the points projecting into a known mask, the
// cluster step removes a car that is half outside the image and nothing next to it.
#include <riw/core/error.hpp>
#include <riw/slam/dynamic/clustering.hpp>
#include <riw/slam/dynamic/dynamic_filter.hpp>
#include <riw/slam/dynamic/ground.hpp>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <set>

namespace riw::slam {
namespace {

constexpr int kWidth = 640, kHeight = 480;
constexpr double kF = 500, kCx = 320, kCy = 240;

// Camera 2 = camera 0 with P = K [I | 0]; velodyne -> camera: x_cam = -y, y_cam = -z, z_cam = x.
// So a velodyne point (X, Y, Z) lands on u = cx - f Y / X, v = cy - f Z / X.
KittiCalibration makeCalibration() {
  KittiCalibration c;
  Matrix34d P = Matrix34d::Zero();
  P(0, 0) = kF, P(1, 1) = kF, P(0, 2) = kCx, P(1, 2) = kCy, P(2, 2) = 1;
  for (auto& p : c.P) p = P;
  Eigen::Matrix3d R;
  R << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  c.T_cam0_velo = SE3(R, Eigen::Vector3d::Zero());
  return c;
}

// The velodyne point at depth X that projects to the pixel centre (u + 0.5, v + 0.5).
Eigen::Vector3f pointAtPixel(int u, int v, float X) {
  const float Y = -static_cast<float>((u + 0.5 - kCx) / kF) * X;
  const float Z = -static_cast<float>((v + 0.5 - kCy) / kF) * X;
  return {X, Y, Z};
}

InstanceMasks rectangleMask(const cv::Rect& r) {
  InstanceMasks m;
  m.ids = cv::Mat::zeros(kHeight, kWidth, CV_16UC1);
  m.ids(r).setTo(7);
  m.scores[7] = 0.9f;
  return m;
}

DynamicFilterConfig exactConfig() {
  DynamicFilterConfig c;
  c.lidar_dilation_px = 0;
  c.cluster_step = false;
  return c;
}

TEST(DynamicFilterMask, RemovesExactlyThePointsInsideTheMask) {
  const cv::Rect rect(300, 200, 80, 60);
  PointCloud scan;
  std::set<size_t> inside;
  for (int v = 0; v < kHeight; v += 3)
    for (int u = 0; u < kWidth; u += 3) {
      if (rect.contains({u, v})) inside.insert(scan.size());
      scan.push(pointAtPixel(u, v, 10.f + static_cast<float>(u % 7)), static_cast<float>(u));
    }
  // Behind the camera, mirrored onto the mask: must not be removed. Same for a NaN point.
  const size_t behind = scan.size();
  scan.push(-pointAtPixel(340, 230, 10.f), 0.f);
  scan.push(Eigen::Vector3f(std::nanf(""), 0.f, 0.f), 0.f);
  scan.label.assign(scan.size(), 40);

  const DynamicFilter filter(exactConfig(), makeCalibration(), {kWidth, kHeight});
  const DynamicFilterResult r = filter.filter(scan, rectangleMask(rect));
  ASSERT_EQ(r.removal.size(), scan.size());
  for (size_t i = 0; i < scan.size(); ++i)
    EXPECT_EQ(r.removal[i] == Removal::kMask, inside.count(i) == 1) << "point " << i;
  EXPECT_EQ(r.removal[behind], Removal::kKept);
  EXPECT_EQ(r.counts.mask_removed, inside.size());
  EXPECT_EQ(r.counts.cluster_removed, 0u);
  EXPECT_EQ(r.counts.in_image, scan.size() - 2);
  EXPECT_EQ(r.removed.size(), inside.size());
  EXPECT_EQ(r.kept.size(), scan.size() - inside.size());
  EXPECT_EQ(r.removed.label.size(), r.removed.size());
  ASSERT_EQ(r.removed.dynamic.size(), r.removed.size());
  for (uint8_t d : r.removed.dynamic) EXPECT_EQ(d, 1);
  // Removed points keep their coordinates and intensities, in scan order.
  size_t k = 0;
  for (size_t i : inside) {
    EXPECT_EQ(r.removed.xyz[k], scan.xyz[i]);
    EXPECT_EQ(r.removed.intensity[k], scan.intensity[i]);
    ++k;
  }
  PointCloud flagged = scan;
  markDynamic(flagged, r);
  for (size_t i = 0; i < scan.size(); ++i) EXPECT_EQ(flagged.dynamic[i], inside.count(i) ? 1 : 0);
}

TEST(DynamicFilterMask, DilationGrowsTheLidarAndVisualMasks) {
  const cv::Rect rect(300, 200, 80, 60);
  DynamicFilterConfig config = exactConfig();
  config.lidar_dilation_px = 2;
  config.visual_dilation_px = 5;
  // Points just outside the middle of the right edge at 1..6 px.
  PointCloud scan;
  for (int d = 1; d <= 6; ++d) scan.push(pointAtPixel(rect.x + rect.width - 1 + d, rect.y + 30, 12.f), 0.f);
  const DynamicFilter filter(config, makeCalibration(), {kWidth, kHeight});
  const DynamicFilterResult r = filter.filter(scan, rectangleMask(rect));
  for (int d = 1; d <= 6; ++d) EXPECT_EQ(r.removal[d - 1] == Removal::kMask, d <= 2) << d << " px outside";
  ASSERT_EQ(r.visual_exclusion.type(), CV_8UC1);
  const int y = rect.y + 30, right = rect.x + rect.width - 1;
  EXPECT_EQ(r.visual_exclusion.at<uint8_t>(y, right + 5), 255);
  EXPECT_EQ(r.visual_exclusion.at<uint8_t>(y, right + 6), 0);
  EXPECT_EQ(r.visual_exclusion.at<uint8_t>(rect.y + 10, rect.x + 10), 255);
  EXPECT_EQ(cv::countNonZero(filter.visualExclusionMask(InstanceMasks{})), 0);
}

TEST(DynamicFilterMask, EmptyMasksRemoveNothingAndWrongSizesAreRejected) {
  PointCloud scan;
  for (int u = 0; u < kWidth; u += 10) scan.push(pointAtPixel(u, 240, 8.f), 0.f);
  const DynamicFilter filter(DynamicFilterConfig{}, makeCalibration(), {kWidth, kHeight});
  const DynamicFilterResult r = filter.filter(scan, InstanceMasks{});
  EXPECT_EQ(r.counts.removed(), 0u);
  EXPECT_EQ(r.kept.size(), scan.size());
  InstanceMasks wrong;
  wrong.ids = cv::Mat::ones(100, 100, CV_16UC1);
  wrong.scores[1] = 1.f;
  EXPECT_THROW(filter.filter(scan, wrong), Error);
  EXPECT_EQ(filter.filter(PointCloud{}, rectangleMask({0, 0, 10, 10})).counts.input, 0u);
}

// Surface samples of an axis-aligned box.
void addBox(PointCloud& cloud, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, float step) {
  for (float x = lo.x(); x <= hi.x() + 1e-4f; x += step)
    for (float y = lo.y(); y <= hi.y() + 1e-4f; y += step)
      for (float z = lo.z(); z <= hi.z() + 1e-4f; z += step) {
        const bool face = std::abs(x - lo.x()) < 1e-4f || std::abs(x - hi.x()) < step * 0.5f ||
                          std::abs(y - lo.y()) < 1e-4f || std::abs(y - hi.y()) < step * 0.5f ||
                          std::abs(z - lo.z()) < 1e-4f || std::abs(z - hi.z()) < step * 0.5f;
        if (face) cloud.push({x, y, z}, 1.f);
      }
}

struct Scene {
  PointCloud scan;
  size_t car_begin = 0, car_end = 0, wall_begin = 0, wall_end = 0, pole_begin = 0, pole_end = 0;
};

// Ground at z = -1.73, a car straddling the left image border (the border is y = 0.64 x), a wall
// 2.2 m beyond the car outside the image and a pole inside the image.
Scene halfVisibleCarScene() {
  Scene s;
  for (float x = 2.f; x <= 30.f; x += 0.25f)
    for (float y = -8.f; y <= 14.f; y += 0.25f) s.scan.push({x, y, -1.73f}, 0.f);
  s.car_begin = s.scan.size();
  addBox(s.scan, {8.f, 5.5f, -1.4f}, {12.5f, 7.3f, -0.2f}, 0.1f);
  s.car_end = s.wall_begin = s.scan.size();
  for (float x = 2.f; x <= 12.f; x += 0.1f)
    for (float z = -1.4f; z <= 2.f; z += 0.1f) s.scan.push({x, 9.5f, z}, 0.f);
  s.wall_end = s.pole_begin = s.scan.size();
  addBox(s.scan, {15.f, -2.f, -1.5f}, {15.3f, -1.7f, 2.5f}, 0.1f);
  s.pole_end = s.scan.size();
  return s;
}

// A segmenter-like mask: the silhouette of the car's in-image points.
InstanceMasks carSilhouette(const Scene& s, const DynamicFilter& f) {
  InstanceMasks m;
  m.ids = cv::Mat::zeros(kHeight, kWidth, CV_16UC1);
  for (size_t i = s.car_begin; i < s.car_end; ++i) {
    int u, v;
    if (f.projectToPixel(s.scan.xyz[i], u, v)) cv::circle(m.ids, {u, v}, 2, cv::Scalar(3), cv::FILLED);
  }
  m.scores[3] = 0.8f;
  return m;
}

TEST(DynamicFilterCluster, RemovesTheWholeHalfVisibleCarAndNothingNextToIt) {
  const Scene s = halfVisibleCarScene();
  DynamicFilterConfig config;
  config.lidar_dilation_px = 0;
  const DynamicFilter filter(config, makeCalibration(), {kWidth, kHeight});
  const InstanceMasks mask = carSilhouette(s, filter);

  size_t car_in_image = 0, car_masked = 0;
  for (size_t i = s.car_begin; i < s.car_end; ++i) {
    int u, v;
    if (!filter.projectToPixel(s.scan.xyz[i], u, v)) continue;
    ++car_in_image;
    car_masked += mask.ids.at<uint16_t>(v, u) ? 1 : 0;
  }
  const size_t car = s.car_end - s.car_begin;
  ASSERT_GT(car_in_image, car / 5) << "the car must be partly in the image";
  ASSERT_LT(car_in_image, car * 4 / 5) << "the car must be partly outside the image";

  const DynamicFilterResult r = filter.filter(s.scan, mask);
  for (size_t i = s.car_begin; i < s.car_end; ++i) EXPECT_NE(r.removal[i], Removal::kKept) << "car point " << i;
  for (size_t i = s.wall_begin; i < s.wall_end; ++i) EXPECT_EQ(r.removal[i], Removal::kKept) << "wall point " << i;
  for (size_t i = s.pole_begin; i < s.pole_end; ++i) EXPECT_EQ(r.removal[i], Removal::kKept) << "pole point " << i;
  // Ground points go only where they project into the mask, never by the cluster step.
  for (size_t i = 0; i < s.car_begin; ++i) EXPECT_NE(r.removal[i], Removal::kCluster) << "ground point " << i;
  EXPECT_EQ(r.counts.clusters_removed, 1u);
  EXPECT_EQ(r.counts.cluster_removed, car - car_masked);
  EXPECT_GE(r.counts.mask_removed, car_masked);

  // Without the cluster step only the masked part of the car goes.
  config.cluster_step = false;
  const DynamicFilter mask_only(config, makeCalibration(), {kWidth, kHeight});
  const DynamicFilterResult m = mask_only.filter(s.scan, mask);
  size_t car_removed = 0;
  for (size_t i = s.car_begin; i < s.car_end; ++i) car_removed += m.removal[i] != Removal::kKept;
  EXPECT_EQ(car_removed, car_masked);
  EXPECT_EQ(m.counts.cluster_removed, 0u);
}

TEST(DynamicFilterFlags, RemovesFlaggedPointsInAndOutOfTheImageAndRejectsAWrongCount) {
  // A LiDAR segmenter flags the car's points itself: the flagged ones go wherever they are
  // (outside the image too), and they seed the cluster step like masked points.
  const Scene s = halfVisibleCarScene();
  DynamicFilterConfig config;
  const DynamicFilter filter(config, makeCalibration(), {kWidth, kHeight});
  InstanceMasks flags;
  flags.ids = cv::Mat::zeros(kHeight, kWidth, CV_16UC1);  // no image instance
  flags.moving_points.assign(s.scan.size(), 0);
  size_t flagged = 0, flagged_outside = 0;
  for (size_t i = s.car_begin; i < s.car_end; i += 2) {  // every other car point
    flags.moving_points[i] = 1;
    ++flagged;
    int u, v;
    flagged_outside += !filter.projectToPixel(s.scan.xyz[i], u, v);
  }
  ASSERT_GT(flagged_outside, 0u);
  EXPECT_TRUE(flags.hasMovingPoints());
  EXPECT_FALSE(flags.empty());
  const DynamicFilterResult r = filter.filter(s.scan, flags);
  EXPECT_EQ(r.counts.flag_removed, flagged);
  EXPECT_EQ(r.counts.mask_removed, 0u);
  for (size_t i = s.car_begin; i < s.car_end; ++i) EXPECT_NE(r.removal[i], Removal::kKept) << "car point " << i;
  for (size_t i = s.wall_begin; i < s.wall_end; ++i) EXPECT_EQ(r.removal[i], Removal::kKept) << "wall point " << i;
  EXPECT_EQ(r.counts.removed(), s.car_end - s.car_begin);
  EXPECT_EQ(r.removed.size(), r.counts.removed());
  // Flags of another scan are an error, not a silent mismatch.
  flags.moving_points.resize(s.scan.size() - 1);
  EXPECT_THROW(filter.filter(s.scan, flags), Error);
}

TEST(DynamicFilterCluster, KeepsAClusterWhoseMaskedFractionIsSmall) {
  // A 12 m wall in the image with a small mask blob on it: the blob's points go, the wall stays.
  PointCloud scan;
  for (float y = -6.f; y <= 6.f; y += 0.1f)
    for (float z = -1.f; z <= 1.f; z += 0.1f) scan.push({15.f, y, z}, 0.f);
  const DynamicFilter filter(DynamicFilterConfig{}, makeCalibration(), {kWidth, kHeight});
  const DynamicFilterResult r = filter.filter(scan, rectangleMask({310, 230, 20, 20}));
  EXPECT_GT(r.counts.mask_removed, 0u);
  EXPECT_EQ(r.counts.cluster_removed, 0u);
  EXPECT_EQ(r.counts.clusters_tested, 1u);
  EXPECT_EQ(r.counts.clusters_removed, 0u);
}

TEST(GroundClassification, SeparatesRoadFromACarIncludingItsRoof) {
  PointCloud scan;
  for (float x = -20.f; x <= 20.f; x += 0.3f)
    for (float y = -20.f; y <= 20.f; y += 0.3f) scan.push({x, y, -1.73f + 0.01f * x}, 0.f);  // 1 % slope
  const size_t road = scan.size();
  addBox(scan, {6.f, -1.f, -1.35f}, {10.5f, 0.8f, -0.2f}, 0.1f);  // 0.3 m clearance
  const std::vector<uint8_t> ground = classifyGround(scan, GroundConfig{});
  for (size_t i = 0; i < road; ++i) ASSERT_EQ(ground[i], 1) << "road point " << i;
  for (size_t i = road; i < scan.size(); ++i) ASSERT_EQ(ground[i], 0) << "car point " << i;
  // A scan without anything low enough has no ground.
  PointCloud high;
  for (float x = 1.f; x < 10.f; x += 0.5f) high.push({x, 0.f, 0.5f}, 0.f);
  for (uint8_t g : classifyGround(high, GroundConfig{})) EXPECT_EQ(g, 0);
}

TEST(VoxelClustering, SeparatesObjectsFartherApartThanTwiceTheTolerance) {
  PointCloud cloud;
  addBox(cloud, {0.f, 0.f, 0.f}, {1.f, 1.f, 1.f}, 0.1f);
  const size_t a = cloud.size();
  addBox(cloud, {2.f, 0.f, 0.f}, {3.f, 1.f, 1.f}, 0.1f);  // 1 m gap
  std::vector<uint32_t> all(cloud.size());
  for (uint32_t i = 0; i < all.size(); ++i) all[i] = i;
  const VoxelClusterer clusters(cloud.xyz, all, 0.4);
  EXPECT_EQ(clusters.allClusters().size(), 2u);
  const auto of_a = clusters.clustersOf({0, 1, 2});
  ASSERT_EQ(of_a.size(), 1u);
  EXPECT_EQ(of_a[0].size(), a);
  for (uint32_t i : of_a[0]) EXPECT_LT(i, a);
  // A tolerance wider than the gap joins them.
  EXPECT_EQ(VoxelClusterer(cloud.xyz, all, 1.1).allClusters().size(), 1u);
}

}  // namespace
}  // namespace riw::slam
