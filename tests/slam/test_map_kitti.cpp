// Real data: kitti-mini 07 and 01 through the DynamicFilter (oracle masks projected from the
// SemanticKITTI moving labels) and MapFusion with ground-truth poses, scored with map-eval's
// SA / DA on the 0.1 m voxel grid. Each stage (mask, cluster, OctoMap with the visibility and
// moving-cluster steps) is scored separately, and the last also without the moving-cluster step.
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/segmentation/oracle_segmenter.hpp>
#include <riw/slam/dynamic/dynamic_filter.hpp>
#include <riw/slam/map/map_evaluation.hpp>
#include <riw/slam/map/map_fusion.hpp>
#include <riw/slam/map/voxel_grid.hpp>

#include <gtest/gtest.h>

#include <cstdio>

#include "test_support.hpp"

namespace riw::slam {
namespace {

struct StageScores {
  MapScores none, mask, cluster, octomap, without_moving;
};

void appendWorld(PointCloud& map, const PointCloud& scan, const SE3& T_world_velo) {
  for (size_t i = 0; i < scan.size(); ++i) map.push((T_world_velo * scan.xyz[i].cast<double>()).cast<float>(), 0.f);
}

// Maps of the whole sequence: no removal, mask step only, mask + cluster steps (all three
// voxel-downsampled accumulations like MapFusion's, before any OctoMap step) and the
// OctoMap-cleaned map of mask + cluster.
StageScores runSequence(const std::string& name) {
  const KittiSequence seq = KittiSequence::open(test::sharedData("kitti-mini/sequences/" + name));
  const SE3& Tr = seq.calibration().T_cam0_velo;
  MapEvalConfig eval;
  eval.voxel = 0.1;
  GroundTruthMap gt(eval);
  DynamicFilterConfig mask_only;
  mask_only.cluster_step = false;
  const DynamicFilter with_clusters(DynamicFilterConfig{}, seq.calibration(), seq.imageSize());
  const DynamicFilter without_clusters(mask_only, seq.calibration(), seq.imageSize());
  MapFusion fusion;
  MapFusionConfig no_moving;
  no_moving.moving.enabled = false;
  MapFusion fusion_without_moving(no_moving);
  PointCloud raw, masked, clustered;
  for (size_t i = 0; i < seq.size(); ++i) {
    const Frame f = seq.load(i);
    const SE3 pose = Tr.inverse() * seq.groundTruth()[i] * Tr;  // velodyne world (z up), as the pipeline's
    gt.addScan(f.scan, pose);
    const InstanceMasks masks = masksFromLabels(f.scan, seq.calibration(), seq.imageSize(), 6);
    const PointCloud kept = with_clusters.filter(f.scan, masks).kept;
    appendWorld(raw, f.scan, pose);
    appendWorld(masked, without_clusters.filter(f.scan, masks).kept, pose);
    appendWorld(clustered, kept, pose);
    fusion.insert(kept, pose, &f.scan);  // range images of the raw scan, as the pipeline does
    fusion_without_moving.insert(kept, pose, &f.scan);
  }
  StageScores s;
  s.none = scoreMap(voxelDownsample(raw, 0.1), gt, eval);
  s.mask = scoreMap(voxelDownsample(masked, 0.1), gt, eval);
  s.cluster = scoreMap(voxelDownsample(clustered, 0.1), gt, eval);
  s.octomap = scoreMap(fusion.cleanedMap(), gt, eval);
  s.without_moving = scoreMap(fusion_without_moving.cleanedMap(), gt, eval);
  auto line = [&](const char* stage, const MapScores& m) {
    std::printf("  %s %-13s SA %6.2f %%  DA %6.2f %%  AA %6.2f %%  (%zu static / %zu dynamic points)\n", name.c_str(),
                stage, 100 * m.sa, 100 * m.da, 100 * m.aa, m.gt_static, m.gt_dynamic);
  };
  line("no removal", s.none);
  line("mask", s.mask);
  line("mask+cluster", s.cluster);
  line("+octomap", s.octomap);
  line("(no moving)", s.without_moving);
  return s;
}

TEST(KittiMiniMaps, OracleMasksClustersAndOctomapRemoveTheMovingCars) {
  RIW_REQUIRE_DATA("kitti-mini/sequences", "kitti-mini/poses");
  for (const std::string name : {"07", "01"}) {
    const StageScores s = runSequence(name);
    EXPECT_GE(s.none.sa, 0.99999) << name;  // the accumulated map holds every voxel (float rounding aside)
    EXPECT_DOUBLE_EQ(s.none.da, 0.0) << name;
    EXPECT_GE(s.cluster.da, s.mask.da) << name;
    EXPECT_GE(s.octomap.da, s.cluster.da) << name;
    EXPECT_GE(s.mask.sa, 0.99) << name;
    EXPECT_GE(s.octomap.sa, 0.99) << name;
    EXPECT_GE(s.octomap.da, 0.9) << name;
    // The LiDAR moving-cluster step finds no false motion here (parked cars, walls cut by their
    // shadows, a raised road under a moving car), so it costs no SA.
    EXPECT_GE(s.octomap.sa, s.without_moving.sa - 0.0005) << name;
    EXPECT_GE(s.octomap.da, s.without_moving.da) << name;
  }
}

}  // namespace
}  // namespace riw::slam
