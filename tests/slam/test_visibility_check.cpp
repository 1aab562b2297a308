// VisibilityCheck / MapFusion's visibility step: a box that moved away after the first scan and a
// box that appears only in the last scan (which ray carving cannot free: no later scan crosses it)
// are both removed because the other scan saw through them, while the wall and the road stay.
#include <riw/core/config.hpp>
#include <riw/core/error.hpp>
#include <riw/slam/map/map_fusion.hpp>
#include <riw/slam/map/range_image.hpp>
#include <riw/slam/map/visibility_check.hpp>

#include <gtest/gtest.h>

#include <random>

#include "box_scene.hpp"

#include <cmath>
#include <limits>
#include <optional>

namespace riw::slam {
namespace {

using box_scene::Box;
using box_scene::castScan;
using box_scene::poseAt;


const Box kWall{{30.f, -15.f, 0.f}, {30.5f, 15.f, 5.f}};
const Box kMovedAway{{10.f, 2.f, 0.f}, {14.f, 4.f, 1.5f}};  // scan 1 only
const Box kAppears{{13.f, -4.f, 0.f}, {17.f, -2.f, 1.5f}};  // last scan only


// Box points above the ground band (the lowest 0.25 m are classified ground and kept untested,
// and within one pixel of the road a see-through test cannot tell them from it), box points in
// the band, and the rest (road, wall).
struct Counts {
  size_t moved = 0, appears = 0, band = 0, still = 0;
};
Counts count(const PointCloud& map) {
  Counts c;
  for (const Eigen::Vector3f& p : map.xyz) {
    const bool on_box = (kMovedAway.contains(p, 0.1f) || kAppears.contains(p, 0.1f)) && p.z() > 0.03f;
    if (on_box && p.z() < 0.3f) ++c.band;
    else if (on_box) ++(kMovedAway.contains(p, 0.1f) ? c.moved : c.appears);
    else ++c.still;
  }
  return c;
}

TEST(RangeImage, KeepsTheNearestReturnAndLooksAroundThePixel) {
  SphericalRangeImage image;
  EXPECT_EQ(image.width(), 1800);
  EXPECT_EQ(image.height(), 70);
  image.add({10.f, 0.f, 0.f});
  image.add({20.f, 0.f, 0.f});  // same direction, farther: the pixel keeps 10 m
  const auto px = image.project({5.f, 0.f, 0.f});
  ASSERT_TRUE(px);
  EXPECT_FLOAT_EQ(px->range, 5.f);
  EXPECT_NEAR(*image.minRangeAround(px->row, px->col, 0), 10.f, 0.01f);
  EXPECT_NEAR(*image.minRangeAround(px->row, (px->col + 1) % image.width(), 1), 10.f, 0.01f);
  EXPECT_FALSE(image.minRangeAround(px->row, (px->col + 2) % image.width(), 1));
  EXPECT_FALSE(image.project({1.f, 0.f, 1.f}));  // 45 deg up: outside the elevation span
  for (float a = -3.14f; a < 3.14f; a += 0.01f)
    EXPECT_NEAR(fastAtan2(std::sin(a), std::cos(a)), a, 2e-5f) << a;
}

TEST(RangeImage, ItsMinFilteredImageHoldsEachWindowsNearestReturn) {
  // Random returns over every direction, a quarter of the pixels left empty, and a cluster at
  // the azimuth seam (column 0 and the last column are neighbours).
  SphericalRangeImage image;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> azimuth(-3.14159f, 3.14159f), elevation(-0.43f, 0.05f), range(2.f, 80.f);
  for (int i = 0; i < 90000; ++i) {
    const float a = azimuth(rng), e = elevation(rng), r = range(rng);
    image.add({r * std::cos(e) * std::cos(a), r * std::cos(e) * std::sin(a), r * std::sin(e)});
  }
  // Nearer than any random return, in the last column: column 0 sees it through the seam.
  const Eigen::Vector3f seam_point(-1.5f * std::cos(0.0005f), 1.5f * std::sin(0.0005f), 0.f);
  image.add(seam_point);
  size_t empty = 0;
  for (int half : {0, 1, 2}) {
    const SphericalRangeImage nearest = image.minFiltered(half);
    for (int r = 0; r < image.height(); ++r)
      for (int c = 0; c < image.width(); ++c) {
        const auto expected = image.minRangeAround(r, c, half);
        const auto got = nearest.rangeAt(r, c);
        ASSERT_EQ(expected.has_value(), got.has_value()) << half << " " << r << " " << c;
        if (expected) ASSERT_FLOAT_EQ(*got, *expected) << half << " " << r << " " << c;
        empty += half == 0 && !got;
      }
  }
  EXPECT_GT(empty, 10000u);  // the test covers empty pixels
  const auto seam = image.project(seam_point);
  ASSERT_TRUE(seam);
  ASSERT_EQ(seam->col, image.width() - 1);
  EXPECT_NEAR(*image.minFiltered(1).rangeAt(seam->row, 0), 1.5f, 0.01f);
  const auto own = image.rangeAt(seam->row, 0);
  EXPECT_TRUE(!own || *own > 1.6f);  // column 0 itself holds a farther return or none
}

TEST(VisibilityCheck, MovedAndAppearingBoxesAreRemovedTheStaticSceneIsKept) {
  MapFusion fusion;  // defaults: visibility enabled
  fusion.insert(castScan(0.f, {kWall, kMovedAway}), poseAt(0.f));
  fusion.insert(castScan(3.f, {kWall, kAppears}), poseAt(3.f));
  EXPECT_EQ(fusion.numVisibilityScans(), 2u);

  const Counts all = count(fusion.accumulatedMap());
  ASSERT_GT(all.moved, 300u);
  ASSERT_GT(all.appears, 300u);
  ASSERT_GT(all.still, 20000u);
  // Ray carving: one later scan does not free the moved box, and nothing frees the new one.
  const Counts octomap = count(fusion.octomapCleanedMap());
  EXPECT_GT(octomap.moved, all.moved / 2);
  EXPECT_EQ(octomap.appears, all.appears);

  const MapCleaning cleaning = fusion.clean();
  const Counts kept = count(cleaning.cleaned);
  const Counts removed = count(cleaning.visibility_removed);
  EXPECT_LE(kept.moved, all.moved / 50) << kept.moved << " of " << all.moved;
  EXPECT_LE(kept.appears, all.appears / 50) << kept.appears << " of " << all.appears;
  EXPECT_GE(kept.still, octomap.still * 998 / 1000) << kept.still << " of " << octomap.still;
  EXPECT_LE(kept.band, all.band) << "the ground band is kept";
  EXPECT_EQ(removed.appears + kept.appears, octomap.appears);
  EXPECT_EQ(cleaning.visibility.removed + cleaning.visibility.propagated, cleaning.visibility_removed.size());
  EXPECT_EQ(fusion.cleanedMap().size(), cleaning.cleaned.size());
  EXPECT_EQ(fusion.visibilityRemoved().size(), cleaning.visibility_removed.size());
}

TEST(VisibilityCheck, StrictGroundTestAndPropagationRemoveTheBoxBottoms) {
  // The lowest 0.25 m of the boxes are classified ground per scan and exempt without the strict
  // ground test; with it (8 cm above the map's ground) and the downward propagation they go too.
  MapFusionConfig c, p;
  c.visibility.ground_exempt_height = 0.08;
  c.visibility.propagate_max_drop = 0.5;
  c.visibility.propagate_radius_cells = 1;
  p.visibility.ground_exempt_height = 0;
  p.visibility.propagate_max_drop = 0;
  p.visibility.propagate_radius_cells = 0;
  MapFusion plain(p), strict(c);
  for (MapFusion* f : {&plain, &strict}) {
    f->insert(castScan(0.f, {kWall, kMovedAway}), poseAt(0.f));
    f->insert(castScan(3.f, {kWall, kAppears}), poseAt(3.f));
  }
  const Counts all = count(strict.accumulatedMap());
  ASSERT_GT(all.band, 50u);
  const MapCleaning before = plain.clean(), after = strict.clean();
  const Counts kept_before = count(before.cleaned), kept = count(after.cleaned);
  // Measured: 193 of 250 band points kept plain (exempt as ground), 54 strict. The invariants:
  // exempt, most of the band stays; tested and propagated into, most of it goes.
  EXPECT_GT(kept_before.band, all.band / 2) << kept_before.band << " of " << all.band;
  EXPECT_LT(kept.band, all.band * 3 / 10) << kept.band << " of " << all.band;
  EXPECT_LT(kept.band, kept_before.band / 3) << kept.band << " vs " << kept_before.band;
  EXPECT_LE(kept.moved + kept.appears, kept_before.moved + kept_before.appears);
  EXPECT_EQ(kept.still, kept_before.still);  // the road and the wall lose nothing
  EXPECT_GT(after.visibility.propagated, 0u);
  EXPECT_EQ(after.visibility.removed + after.visibility.propagated, after.visibility_removed.size());
}

TEST(VisibilityCheck, OnASlopeTheRoadUnderAndAroundARemovedBoxStays) {
  // The two-scan scene on a 5 % grade (the whole world pitched, as a car driving uphill sees it).
  // The road under and around the boxes is fused (the moved box's place by scan 2); the downward
  // propagation from the removed boxes reaches road voxels that the strict ground test does not
  // call road. With the window's minimum as the ground, the road 1.25 m up the grade reads 6 cm
  // above it; the fitted plane puts it at 0.
  const SE3 pitch(Eigen::Quaterniond(Eigen::AngleAxisd(-std::atan(0.05), Eigen::Vector3d::UnitY())),
                  Eigen::Vector3d::Zero());
  MapFusionConfig plane_config, minimum_config;
  minimum_config.visibility.ground_plane = false;
  MapFusion plane(plane_config), minimum(minimum_config);
  for (MapFusion* f : {&plane, &minimum}) {
    f->insert(castScan(0.f, {kWall, kMovedAway}), pitch * poseAt(0.f));
    f->insert(castScan(3.f, {kWall, kAppears}), pitch * poseAt(3.f));
  }
  const SE3 level = pitch.inverse();
  const auto countLevelled = [&](const PointCloud& map, auto&& predicate) {
    size_t n = 0;
    for (const Eigen::Vector3f& q : map.xyz) n += predicate(Eigen::Vector3f((level * q.cast<double>()).cast<float>()));
    return n;
  };
  const auto nearBoxRoad = [&](const PointCloud& map) {
    return countLevelled(map, [](const Eigen::Vector3f& p) {
      const Eigen::Vector3f column(p.x(), p.y(), 0.5f);
      return (kMovedAway.contains(column, 0.3f) || kAppears.contains(column, 0.3f)) && std::abs(p.z()) < 0.03f;
    });
  };
  const auto boxes = [&](const PointCloud& map) {
    return countLevelled(map, [](const Eigen::Vector3f& p) {
      return (kMovedAway.contains(p, 0.1f) || kAppears.contains(p, 0.1f)) && p.z() > 0.3f;
    });
  };
  const size_t road = nearBoxRoad(plane.accumulatedMap()), box = boxes(plane.accumulatedMap());
  ASSERT_GT(road, 300u);
  ASSERT_GT(box, 600u);
  const MapCleaning with_plane = plane.clean(), with_minimum = minimum.clean();
  const size_t kept_plane = nearBoxRoad(with_plane.cleaned), kept_minimum = nearBoxRoad(with_minimum.cleaned);
  std::printf("  road under and around the boxes: %zu fused, kept %zu (plane) / %zu (window minimum)\n", road,
              kept_plane, kept_minimum);
  EXPECT_GE(kept_plane, road * 99 / 100) << kept_plane << " of " << road;
  EXPECT_LT(kept_minimum, road * 9 / 10) << kept_minimum << " of " << road;
  EXPECT_LE(boxes(with_plane.cleaned), box / 50);  // the boxes still go
}

TEST(VisibilityCheck, RangeImagesOfUnfusedScansAlsoSeeThrough) {
  // The appearing box is fused with scan 2 only; scan 1 is stored as a range image only, and is
  // the only scan that sees through the box.
  MapFusionConfig one_scan;
  one_scan.visibility.min_see_through = 1;
  MapFusion fusion(one_scan);
  fusion.addVisibilityScan(castScan(0.f, {kWall}), poseAt(0.f));
  fusion.insert(castScan(3.f, {kWall, kAppears}), poseAt(3.f));
  EXPECT_EQ(fusion.numScans(), 1u);
  EXPECT_EQ(fusion.numVisibilityScans(), 2u);
  const Counts all = count(fusion.accumulatedMap());
  const Counts kept = count(fusion.cleanedMap());
  EXPECT_LE(kept.appears, all.appears / 50);
  EXPECT_GE(kept.still, all.still * 998 / 1000);
}

TEST(VisibilityCheck, DisabledOrTooFewSeeThroughScansKeepsTheBox) {
  MapFusionConfig off;
  off.visibility.enabled = false;
  MapFusionConfig strict;
  strict.visibility.min_see_through = 2;
  MapFusion a(off), b(strict);
  for (MapFusion* f : {&a, &b}) {
    f->insert(castScan(0.f, {kWall}), poseAt(0.f));
    f->insert(castScan(3.f, {kWall, kAppears}), poseAt(3.f));
  }
  EXPECT_EQ(a.numVisibilityScans(), 0u);
  EXPECT_TRUE(a.visibilityRemoved().empty());
  EXPECT_EQ(a.cleanedMap().size(), a.octomapCleanedMap().size());
  EXPECT_EQ(count(b.cleanedMap()).appears, count(b.octomapCleanedMap()).appears);
}

TEST(VisibilityCheck, ConfigKeysAreReadAndChecked) {
  ConfigReader r = ConfigReader::fromString(
      "visibility: {enabled: false, azimuth_step_deg: 0.3, half_window: 2, margin: 0.7, min_see_through: 3,\n"
      "             ground_exempt_height: 0.06, ground_cell: 0.4, ground_window_cells: 3, ground_plane: false,\n"
      "             propagate_max_drop: 0.4, propagate_radius_cells: 1, propagate_max_height: 0.7}\n");
  MapFusionConfig c;
  c.read(r);
  r.finish();
  EXPECT_FALSE(c.visibility.enabled);
  EXPECT_FALSE(c.visibility.ground_plane);
  EXPECT_TRUE(MapFusionConfig{}.visibility.ground_plane);
  EXPECT_DOUBLE_EQ(c.visibility.image.azimuth_step_deg, 0.3);
  EXPECT_EQ(c.visibility.half_window, 2);
  EXPECT_DOUBLE_EQ(c.visibility.margin, 0.7);
  EXPECT_EQ(c.visibility.min_see_through, 3);
  EXPECT_DOUBLE_EQ(c.visibility.ground_exempt_height, 0.06);
  EXPECT_DOUBLE_EQ(c.visibility.ground_cell, 0.4);
  EXPECT_EQ(c.visibility.ground_window_cells, 3);
  EXPECT_DOUBLE_EQ(c.visibility.propagate_max_drop, 0.4);
  EXPECT_EQ(c.visibility.propagate_radius_cells, 1);
  EXPECT_DOUBLE_EQ(c.visibility.propagate_max_height, 0.7);
  ConfigReader bad = ConfigReader::fromString("visibility: {margins: 1}\n");
  MapFusionConfig d;
  d.read(bad);
  EXPECT_THROW(bad.finish(), Error);
}

}  // namespace
}  // namespace riw::slam
