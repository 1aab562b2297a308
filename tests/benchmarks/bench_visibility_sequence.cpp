// Map cleaning on a written synthetic sequence at ground-truth poses (no odometry error): every
// keyframe 6 m apart is fused with the moving points inside camera 2's image removed (what
// oracle masks remove), range images of the frames every Arg metres are stored as well, and the
// OctoMap-only and the visibility-checked maps are scored (SA / DA over the full scans of the
// fused frames, map_evaluation.hpp on the 0.1 m grid). Times clean().
//   ./build-vis/apps/riwslam synth --out /tmp/vis/jam --frames 300 --seed 7 --scenario jam
//   RIW_VIS_SEQUENCE=/tmp/vis/jam/sequences/00 [RIW_VIS_CONFIG=fusion.yaml] [RIW_VIS_FUSE_DISTANCE=0]
//   [RIW_VIS_EXPLAIN=1] [RIW_VIS_BOXES=1] ./build-vis/tests/bench_visibility_sequence
// kitti-mini (ground truth from kitti-gt-poses): RIW_VIS_FUSE_DISTANCE=0 fuses every frame.
#include <riw/core/config.hpp>
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/slam/map/map_evaluation.hpp>
#include <riw/slam/map/map_fusion.hpp>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <memory>

namespace {

using namespace riw;

constexpr double kFuseDistance = 6.0;  // PipelineConfig::fusion_min_distance; RIW_VIS_FUSE_DISTANCE overrides

bool isMoving(const PointCloud& scan, size_t i) { return scan.hasLabels() && isMovingClass(labelClass(scan.label[i])); }

/// Prints why the moving points left in the cleaned map stayed (RIW_VIS_EXPLAIN=1).
void explainResidual(const slam::MapFusion& fusion, const PointCloud& cleaned, const slam::GroundTruthMap& gt,
                     const slam::MapEvalConfig& eval) {
  const float inv = static_cast<float>(1.0 / eval.voxel);
  slam::VoxelHashMap moving(1 << 16);
  const PointCloud g = gt.points();
  for (size_t i = 0; i < g.size(); ++i)
    if (g.dynamic[i]) moving.insert(slam::packVoxelKey(slam::voxelKeyOf(g.xyz[i], inv)), 1);
  size_t n = 0, unprojected = 0, only_seen = 0, hidden = 0, through_kept = 0;
  std::vector<size_t> z_hist(12, 0);
  for (const Eigen::Vector3f& p : cleaned.xyz) {
    if (moving.find(slam::packVoxelKey(slam::voxelKeyOf(p, inv))) == slam::VoxelHashMap::kNone) continue;
    ++n;
    const slam::PointVisibility v = fusion.visibility().observe(p);
    if (v.projected() == 0) ++unprojected;
    else if (v.through > 0) ++through_kept;
    else if (v.seen > 0) ++only_seen;
    else ++hidden;
    ++z_hist[static_cast<size_t>(std::clamp((p.z() + 1.73f) / 0.25f, 0.f, 11.f))];
  }
  std::printf("moving voxels kept: %zu (not projected %zu, only seen %zu, occluded/no return %zu, seen through but kept "
              "(ground) %zu)\nheight above the sensor's road level (0.25 m bins):",
              n, unprojected, only_seen, hidden, through_kept);
  for (size_t z : z_hist) std::printf(" %zu", z);
  std::printf("\n");
}

/// Prints each moving-cluster box with the ground-truth static / dynamic points inside it
/// (RIW_VIS_BOXES=1): a box over static points is a false motion.
void printMovingBoxes(const slam::MapFusion& fusion, const slam::GroundTruthMap& gt) {
  if (fusion.movingClusters().numScans() == 0) return;
  const auto boxes = fusion.movingClusters().movingBoxes(&fusion.visibility());
  const PointCloud g = gt.points();
  for (size_t k = 0; k < boxes.size(); ++k)
    for (const slam::ClusterBox& b : boxes[k]) {
      size_t n_static = 0, n_dynamic = 0;
      for (size_t i = 0; i < g.size(); ++i)
        if ((g.xyz[i].array() >= b.lo.array() - 0.1f).all() && (g.xyz[i].array() <= b.hi.array() + 0.1f).all())
          ++(g.dynamic[i] ? n_dynamic : n_static);
      std::printf("scan %zu box [%.1f %.1f %.1f]-[%.1f %.1f %.1f] %d voxels: %zu static / %zu dynamic points\n", k,
                  b.lo.x(), b.lo.y(), b.lo.z(), b.hi.x(), b.hi.y(), b.hi.z(), b.points, n_static, n_dynamic);
    }
}

void BM_CleanSequenceAtGroundTruth(benchmark::State& state) {
  const char* dir = std::getenv("RIW_VIS_SEQUENCE");
  if (!dir) {
    state.SkipWithError("set RIW_VIS_SEQUENCE to a synthetic sequence directory");
    return;
  }
  const KittiSequence seq = KittiSequence::open(dir);
  slam::MapFusionConfig config;
  if (const char* yaml = std::getenv("RIW_VIS_CONFIG"); yaml && *yaml) {
    ConfigReader root = ConfigReader::fromFile(yaml);
    ConfigReader f = root.section("fusion");
    config.read(f);
    root.finish();
  }
  const double image_every = static_cast<double>(state.range(0));
  const char* fuse_env = std::getenv("RIW_VIS_FUSE_DISTANCE");
  const double fuse_distance = fuse_env ? std::atof(fuse_env) : kFuseDistance;
  slam::MapFusion fusion(config);
  slam::MapEvalConfig eval;
  eval.voxel = config.map_voxel;
  slam::GroundTruthMap gt(eval);
  const KittiCalibration& calib = seq.calibration();
  const SE3 T_cam0_velo = calib.T_cam_velo(0);
  std::optional<Eigen::Vector3d> last_fused, last_image;
  for (size_t i = 0; i < seq.size(); ++i) {
    const Frame f = seq.load(i);
    const SE3 pose = T_cam0_velo.inverse() * *f.gt_pose * T_cam0_velo;
    const Eigen::Vector3d at = pose.translation();
    const bool fuse = !last_fused || (at - *last_fused).norm() >= fuse_distance;
    const bool image = image_every > 0 && (!last_image || (at - *last_image).norm() >= image_every);
    if (!fuse && !image) continue;
    PointCloud cleaned;
    for (size_t k = 0; k < f.scan.size(); ++k) {
      const auto uv = calib.projectVelodyne(2, f.scan.xyz[k].cast<double>());
      const bool in_view = uv && uv->x() >= 0 && uv->y() >= 0 && uv->x() < seq.imageSize().width &&
                           uv->y() < seq.imageSize().height;
      if (!(in_view && isMoving(f.scan, k))) cleaned.push(f.scan, k);
    }
    if (fuse) {
      fusion.insert(cleaned, pose, &f.scan);
      gt.addScan(f.scan, pose);
      last_fused = at;
    } else {
      fusion.addVisibilityScan(f.scan, pose);
    }
    if (image || fuse) last_image = at;
  }
  slam::MapCleaning c;
  for (auto _ : state) c = fusion.clean();
  const slam::MapScores octomap = slam::scoreMap(fusion.octomapCleanedMap(), gt, eval);
  const slam::MapScores visible = slam::scoreMap(c.cleaned, gt, eval);
  if (std::getenv("RIW_VIS_EXPLAIN")) explainResidual(fusion, c.cleaned, gt, eval);
  if (std::getenv("RIW_VIS_BOXES")) printMovingBoxes(fusion, gt);
  state.counters["fused"] = static_cast<double>(fusion.numScans());
  state.counters["images"] = static_cast<double>(fusion.numVisibilityScans());
  state.counters["SA_octomap"] = 100 * octomap.sa;
  state.counters["DA_octomap"] = 100 * octomap.da;
  state.counters["SA"] = 100 * visible.sa;
  state.counters["DA"] = 100 * visible.da;
  state.counters["AA"] = 100 * visible.aa;
  state.counters["check_ms"] = c.visibility.ms;
  state.counters["removed"] = static_cast<double>(c.visibility.removed);
}
BENCHMARK(BM_CleanSequenceAtGroundTruth)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
