#include <riw/datasets/kitti_sequence.hpp>
#include <riw/lidar_motion/scan_alignment.hpp>
#include <riw/lidar_motion/scan_motion.hpp>
#include <riw/slam/dynamic/clustering.hpp>
#include <riw/slam/dynamic/ground.hpp>
#include <gtest/gtest.h>
#include <cstdio>
#include <map>
#include "test_support.hpp"
namespace riw::lidar_motion {
TEST(Diag, Seq) {
  const char* name = std::getenv("DIAG_SEQ");
  if (!name) GTEST_SKIP();
  const KittiSequence seq = KittiSequence::open(test::sharedData(std::string("kitti-mini/sequences/") + name), "", false);
  std::vector<PointCloud> scans;
  for (size_t i = 0; i < seq.size(); ++i) scans.push_back(seq.load(i).scan);
  ScanMotionConfig cfg;
  for (int t : {2, 5}) {
    const PointCloud& s = scans[t];
    const std::vector<uint8_t> ground = slam::classifyGround(s, cfg.ground);
    std::vector<NeighbourScan> nb;
    for (int off : {-1, 1}) {
      const SE3 T = alignScans(scans[t + off], scans[t], SE3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(off * 1.0, 0, 0))).T_target_source;
      nb.push_back({&scans[t + off], T.inverse()});
    }
    std::vector<uint32_t> cand;
    for (uint32_t i = 0; i < s.size(); ++i) if (!ground[i] && s.xyz[i].norm() < 50) cand.push_back(i);
    std::vector<int> through(s.size()), cons(s.size());
    for (auto& n : nb) { auto e = seenThrough(s, cand, n, cfg); for (size_t k = 0; k < cand.size(); ++k) { through[cand[k]] += e[k] == Evidence::kSeenThrough; cons[cand[k]] += e[k] == Evidence::kConsistent; } }
    const slam::VoxelClusterer cl(s.xyz, cand, cfg.cluster_tolerance);
    std::printf("frame %d\n", t);
    for (auto& c : cl.allClusters(10)) {
      std::map<uint32_t, int> inst; int th = 0, co = 0, mv = 0;
      Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e9f), hi = -lo;
      for (uint32_t i : c) { lo = lo.cwiseMin(s.xyz[i]); hi = hi.cwiseMax(s.xyz[i]); th += through[i] > 0; co += through[i] == 0 && cons[i] > 0; if (isMovingClass(labelClass(s.label[i]))) { ++mv; inst[s.label[i]]++; } }
      if (mv == 0) continue;
      std::printf("  cluster %zu pts, moving %d, diag %.1f h %.1f, through %d cons %d, centre %.1f %.1f\n", c.size(), mv, (hi-lo).head<2>().norm(), hi.z()-lo.z(), th, co, (lo.x()+hi.x())/2, (lo.y()+hi.y())/2);
    }
    size_t mvtot = 0, mvground = 0, mvfar = 0; for (uint32_t i = 0; i < s.size(); ++i) if (isMovingClass(labelClass(s.label[i]))) { ++mvtot; mvground += ground[i]; mvfar += !ground[i] && s.xyz[i].norm() >= 50; }
    std::printf("  moving total %zu ground %zu far %zu\n", mvtot, mvground, mvfar);
  }
}
}
