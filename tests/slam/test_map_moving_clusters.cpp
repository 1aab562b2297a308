// MovingClusters / MapFusion's moving-cluster step: a platoon of car-sized boxes drives along the
// lane beside the sensor, each car filling the place the next one left, with nothing behind the
// lane, so no scan ever sees through a car's place (the visibility check keeps them); the cars'
// world-frame shift between stored scans removes them, while a parked car and a wall (static:
// in place in every scan) are kept whole.
#include <riw/core/config.hpp>
#include <riw/core/error.hpp>
#include <riw/slam/map/map_fusion.hpp>
#include <riw/slam/map/moving_clusters.hpp>
#include <riw/slam/map/visibility_check.hpp>

#include <gtest/gtest.h>

#include "box_scene.hpp"

#include <cmath>
#include <limits>
#include <optional>
#include <utility>

namespace riw::slam {
namespace {

using box_scene::Box;
using box_scene::poseAt;

/// The boxes only (no road: nothing is measured behind the lane).
PointCloud castLaneScan(float x, const std::vector<Box>& boxes) { return box_scene::castScan(x, boxes, false); }



constexpr int kScans = 5;
constexpr float kEgoStep = 2.f;     // m between stored scans
constexpr float kCarStep = 3.f;     // m the platoon moves between them
constexpr float kPeriod = 5.f;      // 4 m cars, 1 m gaps
const Box kParked{{10.f, -4.8f, 0.3f}, {14.5f, -3.f, 1.8f}};
const Box kWall{{-25.f, -9.f, 0.f}, {35.f, -8.5f, 4.f}};

std::vector<Box> platoonAt(int k) {
  std::vector<Box> cars;
  for (int j = 0; j < 10; ++j) {
    const float x = -22.f + kPeriod * j + kCarStep * k;
    cars.push_back({{x, 3.f, 0.3f}, {x + 4.f, 4.8f, 1.8f}});
  }
  return cars;
}

struct Counts {
  size_t platoon = 0, parked = 0, wall = 0, other = 0;
};
Counts count(const PointCloud& map) {
  Counts c;
  for (const Eigen::Vector3f& p : map.xyz) {
    bool on_platoon = false;
    for (int k = 0; k < kScans && !on_platoon; ++k)
      for (const Box& b : platoonAt(k)) on_platoon = on_platoon || b.contains(p, 0.1f);
    if (on_platoon) ++c.platoon;
    else if (kParked.contains(p, 0.1f)) ++c.parked;
    else if (kWall.contains(p, 0.1f)) ++c.wall;
    else ++c.other;
  }
  return c;
}

void fill(MapFusion& f) {
  for (int k = 0; k < kScans; ++k) {
    std::vector<Box> scene = platoonAt(k);
    scene.push_back(kParked);
    scene.push_back(kWall);
    f.insert(castLaneScan(kEgoStep * k, scene), poseAt(kEgoStep * k));
  }
}

TEST(MovingClusters, PlatoonCarsThatNoScanSeesThroughAreRemoved) {
  MapFusionConfig on_config, off_config;
  on_config.moving.enabled = true;
  off_config.moving.enabled = false;
  MapFusion on(on_config), off(off_config);
  fill(on);
  fill(off);

  const Counts all = count(on.accumulatedMap());
  ASSERT_GT(all.platoon, 2000u);
  ASSERT_GT(all.parked, 300u);
  ASSERT_GT(all.wall, 2000u);
  EXPECT_EQ(all.other, 0u);

  // Without the step: nothing sees through the platoon's places, so it mostly stays.
  const MapCleaning plain = off.clean();
  const Counts plain_kept = count(plain.cleaned);
  EXPECT_GT(plain_kept.platoon, all.platoon / 2) << plain_kept.platoon << " of " << all.platoon;

  const MapCleaning cleaning = on.clean();
  const Counts kept = count(cleaning.cleaned);
  const Counts octomap = count(on.octomapCleanedMap());
  EXPECT_EQ(cleaning.moving.scans, static_cast<size_t>(kScans));
  EXPECT_GT(cleaning.moving.moving_clusters, 10u);
  // 13314 of 13363 platoon points kept without the step, 1938 with it (the platoon's end cars,
  // partly out of range, are not all caught, nor cars whose place the next car refills so exactly
  // that the next scan sees them in place); the parked car is kept whole, and so is the wall, though
  // the parked car's occlusion shadow cuts it into car-sized pieces that move with the ego.
  // The invariant: the step removes at least 5/6 of the platoon (measured: 86 %).
  EXPECT_GE(plain_kept.platoon, all.platoon * 99 / 100);
  EXPECT_LE(kept.platoon, all.platoon / 6) << kept.platoon << " of " << all.platoon;
  EXPECT_EQ(kept.parked, octomap.parked);
  EXPECT_EQ(kept.parked, plain_kept.parked);
  EXPECT_EQ(plain_kept.wall, octomap.wall);
  EXPECT_EQ(kept.wall, plain_kept.wall);
  EXPECT_GT(cleaning.moving.seen_in_place, 0u);
  EXPECT_EQ(cleaning.visibility.removed + cleaning.visibility.propagated, cleaning.visibility_removed.size());
}

// The parked car's occlusion shadow cuts the wall's top stripe into car-sized pieces that slide
// along with the ego; the other scan still measures each piece where it was, so none moves.
TEST(MovingClusters, WallPiecesCutByAShadowAreSeenInPlace) {
  MapFusionConfig with, without;
  with.moving.enabled = without.moving.enabled = true;
  without.moving.in_place_seen_fraction = 1.0;  // tests off
  without.moving.max_occluded_fraction = 1.0;
  MapFusion a(with), b(without);
  for (int k = 0; k < kScans; ++k) {
    const PointCloud scan = castLaneScan(kEgoStep * k, {kParked, kWall});
    a.insert(scan, poseAt(kEgoStep * k));
    b.insert(scan, poseAt(kEgoStep * k));
  }
  const MapCleaning ca = a.clean(), cb = b.clean();
  EXPECT_EQ(ca.moving.moving_clusters, 0u);
  EXPECT_GT(ca.moving.seen_in_place + ca.moving.hidden, 0u);
  EXPECT_GT(cb.moving.moving_clusters, 0u);
  EXPECT_EQ(cb.moving.seen_in_place + cb.moving.hidden, 0u);
  EXPECT_EQ(count(ca.cleaned).wall, count(a.accumulatedMap()).wall);
  EXPECT_LT(count(cb.cleaned).wall, count(b.accumulatedMap()).wall);
}

// Scan 1 (same sensor pose) cannot see parked car S1 ahead: a van pulled up in front of it. Parked
// car S2, 4.8 m away, looks like S1 (both show their rear only), so without the occlusion test S1
// "moved" to S2's place.
TEST(MovingClusters, ACarHiddenInTheNextScanHasNotMoved) {
  const Box s1{{20.f, -0.9f, 0.3f}, {24.f, 0.9f, 1.8f}}, s2{{22.f, 3.5f, 0.3f}, {26.f, 5.3f, 1.8f}};
  const Box in_front{{12.f, -1.5f, 0.3f}, {13.f, 1.5f, 2.5f}};
  const std::vector<PointCloud> scans = {castLaneScan(0.f, {s1, s2}), castLaneScan(0.f, {s1, s2, in_front})};
  auto cleanedS1 = [&](double max_occluded_fraction, MovingClusterStats* stats) {
    MovingClusterConfig c;
    c.max_occluded_fraction = max_occluded_fraction;
    MovingClusters mc(c);
    VisibilityCheck vis;
    PointCloud map;
    for (const PointCloud& s : scans) {
      mc.addScan(s, poseAt(0.f), {}), vis.addScan(s, poseAt(0.f));
      for (const Eigen::Vector3f& p : s.xyz) map.push(p + Eigen::Vector3f(0.f, 0.f, 1.73f), 1.f);
    }
    const std::vector<uint8_t> dynamic = mc.dynamicFlags(map.xyz, {}, vis, stats);
    size_t kept = 0, all = 0;
    for (size_t i = 0; i < map.size(); ++i)
      if (s1.contains(map.xyz[i], 0.05f)) ++all, kept += !dynamic[i];
    EXPECT_GT(all, 200u);
    return std::make_pair(kept, all);
  };
  MovingClusterStats on, off;
  const auto [kept_on, all_on] = cleanedS1(0.5, &on);
  const auto [kept_off, all_off] = cleanedS1(1.0, &off);
  EXPECT_EQ(kept_on, all_on);
  EXPECT_GT(on.hidden, 0u);
  EXPECT_EQ(on.moving_clusters, 0u);
  EXPECT_GT(off.moving_clusters, 0u);
  EXPECT_LT(kept_off, all_off / 2);
}

TEST(MovingClusters, StaticCarsAreInPlaceAndNotMoving) {
  MovingClusters mc;
  for (int k = 0; k < kScans; ++k)
    mc.addScan(castLaneScan(kEgoStep * k, {kParked}), poseAt(kEgoStep * k), {});
  MovingClusterStats stats;
  const auto boxes = mc.movingBoxes(nullptr, &stats);
  EXPECT_EQ(stats.car_clusters, static_cast<size_t>(kScans));  // the parked car in every scan
  EXPECT_EQ(stats.moving_clusters, 0u);
  for (const auto& b : boxes) EXPECT_TRUE(b.empty());
}

TEST(MovingClusters, ConfigKeys) {
  ConfigReader reader = ConfigReader::fromString(
      "enabled: false\nmin_shift: 1.5\nin_place_seen_fraction: 0.8\nmax_occluded_fraction: 0.6\n"
      "min_seen_points: 7\nmin_height_above_ground: 0.2\n");
  MovingClusterConfig c;
  c.read(reader);
  EXPECT_FALSE(c.enabled);
  EXPECT_DOUBLE_EQ(c.min_shift, 1.5);
  EXPECT_DOUBLE_EQ(c.in_place_seen_fraction, 0.8);
  EXPECT_DOUBLE_EQ(c.max_occluded_fraction, 0.6);
  EXPECT_EQ(c.min_seen_points, 7);
  EXPECT_DOUBLE_EQ(c.min_height_above_ground, 0.2);
  ConfigReader out_of_range = ConfigReader::fromString("in_place_seen_fraction: 1.5\n");
  MovingClusterConfig d;
  EXPECT_THROW(d.read(out_of_range), Error);
  // The section sits under fusion, on by default.
  EXPECT_TRUE(MapFusionConfig{}.moving.enabled);
}

}  // namespace
}  // namespace riw::slam
