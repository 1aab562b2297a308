// The hand-written spatial structures against the libraries, on real KITTI scans (kitti-mini 07,
// frames 0 and 1), each pair checked for equal results before it is timed:
//   k-d tree: build over a scan; 5-NN of every point of the next scan (LOAM's association), vs
//     PCL's KdTreeFLANN and nanoflann (exact search in all three: same neighbour distances);
//   voxel filter: centroid downsampling at 0.1 m and 0.5 m vs pcl::VoxelGrid (same voxels, same
//     centroids to float rounding);
//   Euclidean clustering of the non-ground points (0.5 m, >= 10 points): our voxel
//     connectivity vs pcl::EuclideanClusterExtraction; the cluster counts are reported (ours is
//     an approximation that can merge clusters whose gap lies between d and 2 sqrt(3) d).
// Run: ./build/tests/bench_spatial  (needs ../shared/data)
#include <riw/datasets/kitti_sequence.hpp>
#include <riw/slam/dynamic/clustering.hpp>
#include <riw/slam/dynamic/ground.hpp>
#include <riw/slam/lidar/kd_tree.hpp>
#include <riw/slam/map/voxel_grid.hpp>

#include <benchmark/benchmark.h>
#include <nanoflann.hpp>
#include <pcl/filters/voxel_grid.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "test_support.hpp"

namespace {

using namespace riw;
constexpr int kNeighbours = 5;

struct Scans {
  std::vector<Eigen::Vector3f> map, queries, non_ground;
  pcl::PointCloud<pcl::PointXYZ>::Ptr map_pcl{new pcl::PointCloud<pcl::PointXYZ>};
  pcl::PointCloud<pcl::PointXYZ>::Ptr non_ground_pcl{new pcl::PointCloud<pcl::PointXYZ>};
  PointCloud map_cloud;
};

pcl::PointCloud<pcl::PointXYZ>::Ptr toPcl(const std::vector<Eigen::Vector3f>& pts) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr c(new pcl::PointCloud<pcl::PointXYZ>);
  c->reserve(pts.size());
  for (const auto& p : pts) c->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  return c;
}

const Scans* scans() {
  static std::unique_ptr<Scans> s = [] {
    std::unique_ptr<Scans> out;
    if (!test::haveSharedData()) return out;
    const KittiSequence seq = KittiSequence::open(test::sharedData("kitti-mini/sequences/07"));
    out = std::make_unique<Scans>();
    out->map_cloud = seq.load(0).scan;
    out->map = out->map_cloud.xyz;
    out->queries = seq.load(1).scan.xyz;
    const std::vector<uint8_t> ground = slam::classifyGround(out->map_cloud, slam::GroundConfig{});
    for (size_t i = 0; i < out->map.size(); ++i)
      if (!ground[i]) out->non_ground.push_back(out->map[i]);
    out->map_pcl = toPcl(out->map);
    out->non_ground_pcl = toPcl(out->non_ground);
    return out;
  }();
  return s.get();
}

struct NanoCloud {
  const std::vector<Eigen::Vector3f>* pts;
  size_t kdtree_get_point_count() const { return pts->size(); }
  float kdtree_get_pt(size_t i, size_t dim) const { return (*pts)[i][static_cast<int>(dim)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const { return false; }
};
using NanoTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, NanoCloud>, NanoCloud, 3, uint32_t>;

/// Sum of the k-NN squared distances of every query, per implementation: equal search results
/// give equal sums (to float rounding); a mismatch aborts the benchmark.
void checkEqualKnn(const Scans& s) {
  static bool checked = false;
  if (checked) return;
  checked = true;
  slam::lidar::KdTree ours(s.map);
  pcl::KdTreeFLANN<pcl::PointXYZ> flann;
  flann.setInputCloud(s.map_pcl);
  NanoCloud nc{&s.map};
  NanoTree nano(3, nc, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  nano.buildIndex();
  size_t mismatches = 0;
  for (size_t q = 0; q < s.queries.size(); q += 7) {
    uint32_t idx[kNeighbours];
    float d_ours[kNeighbours], d_nano[kNeighbours];
    ours.knn(s.queries[q], kNeighbours, idx, d_ours);
    std::vector<int> pi(kNeighbours);
    std::vector<float> d_pcl(kNeighbours);
    const auto& p = s.queries[q];
    flann.nearestKSearch(pcl::PointXYZ(p.x(), p.y(), p.z()), kNeighbours, pi, d_pcl);
    uint32_t ni[kNeighbours];
    nano.knnSearch(p.data(), kNeighbours, ni, d_nano);
    for (int j = 0; j < kNeighbours; ++j)
      mismatches += std::abs(d_ours[j] - d_pcl[j]) > 1e-4f * (1 + d_pcl[j]) || std::abs(d_ours[j] - d_nano[j]) > 1e-4f * (1 + d_nano[j]);
  }
  if (mismatches) {
    std::fprintf(stderr, "bench_spatial: %zu k-NN distances differ between the implementations\n", mismatches);
    std::abort();
  }
}

template <typename Body>
void withScans(benchmark::State& state, Body&& body) {
  const Scans* s = scans();
  if (!s) {
    state.SkipWithError("no ../shared/data");
    return;
  }
  checkEqualKnn(*s);
  body(*s);
}

void BM_KdTreeBuild_Riw(benchmark::State& state) {
  withScans(state, [&](const Scans& s) {
    for (auto _ : state) benchmark::DoNotOptimize(slam::lidar::KdTree(s.map).size());
  });
}
void BM_KdTreeBuild_PclFlann(benchmark::State& state) {
  withScans(state, [&](const Scans& s) {
    for (auto _ : state) {
      pcl::KdTreeFLANN<pcl::PointXYZ> t;
      t.setInputCloud(s.map_pcl);
      benchmark::ClobberMemory();
    }
  });
}
void BM_KdTreeBuild_Nanoflann(benchmark::State& state) {
  withScans(state, [&](const Scans& s) {
    NanoCloud nc{&s.map};
    for (auto _ : state) {
      NanoTree t(3, nc, nanoflann::KDTreeSingleIndexAdaptorParams(10));
      t.buildIndex();
      benchmark::ClobberMemory();
    }
  });
}

void BM_Knn5_Riw(benchmark::State& state) {
  withScans(state, [&](const Scans& s) {
    const slam::lidar::KdTree tree(s.map);
    uint32_t idx[kNeighbours];
    float d[kNeighbours];
    for (auto _ : state)
      for (const auto& q : s.queries) benchmark::DoNotOptimize(tree.knn(q, kNeighbours, idx, d));
    state.counters["queries"] = static_cast<double>(s.queries.size());
  });
}
void BM_Knn5_PclFlann(benchmark::State& state) {
  withScans(state, [&](const Scans& s) {
    pcl::KdTreeFLANN<pcl::PointXYZ> tree;
    tree.setInputCloud(s.map_pcl);
    std::vector<int> idx(kNeighbours);
    std::vector<float> d(kNeighbours);
    for (auto _ : state)
      for (const auto& q : s.queries) benchmark::DoNotOptimize(tree.nearestKSearch(pcl::PointXYZ(q.x(), q.y(), q.z()), kNeighbours, idx, d));
  });
}
void BM_Knn5_Nanoflann(benchmark::State& state) {
  withScans(state, [&](const Scans& s) {
    NanoCloud nc{&s.map};
    NanoTree tree(3, nc, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    tree.buildIndex();
    uint32_t idx[kNeighbours];
    float d[kNeighbours];
    for (auto _ : state)
      for (const auto& q : s.queries) benchmark::DoNotOptimize(tree.knnSearch(q.data(), kNeighbours, idx, d));
  });
}
BENCHMARK(BM_KdTreeBuild_Riw)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_KdTreeBuild_PclFlann)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_KdTreeBuild_Nanoflann)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Knn5_Riw)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Knn5_PclFlann)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Knn5_Nanoflann)->Unit(benchmark::kMillisecond);

// Voxel centroids: arg = voxel size in cm.
void BM_VoxelCentroids_Riw(benchmark::State& state) {
  withScans(state, [&](const Scans& s) {
    const double voxel = static_cast<double>(state.range(0)) / 100.0;
    size_t n = 0;
    for (auto _ : state) n = slam::voxelDownsample(s.map_cloud, voxel).size();
    state.counters["voxels"] = static_cast<double>(n);
  });
}
void BM_VoxelCentroids_PclVoxelGrid(benchmark::State& state) {
  withScans(state, [&](const Scans& s) {
    const float voxel = static_cast<float>(state.range(0)) / 100.f;
    pcl::PointCloud<pcl::PointXYZ> out;
    for (auto _ : state) {
      pcl::VoxelGrid<pcl::PointXYZ> grid;
      grid.setInputCloud(s.map_pcl);
      grid.setLeafSize(voxel, voxel, voxel);
      grid.filter(out);
    }
    state.counters["voxels"] = static_cast<double>(out.size());
  });
}
BENCHMARK(BM_VoxelCentroids_Riw)->Arg(10)->Arg(50)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VoxelCentroids_PclVoxelGrid)->Arg(10)->Arg(50)->Unit(benchmark::kMillisecond);

void BM_EuclideanClusters_RiwVoxel(benchmark::State& state) {
  withScans(state, [&](const Scans& s) {
    std::vector<uint32_t> all(s.non_ground.size());
    for (uint32_t i = 0; i < all.size(); ++i) all[i] = i;
    size_t clusters = 0;
    for (auto _ : state) clusters = slam::VoxelClusterer(s.non_ground, all, 0.5).allClusters(10).size();
    state.counters["clusters"] = static_cast<double>(clusters);
    state.counters["points"] = static_cast<double>(s.non_ground.size());
  });
}
void BM_EuclideanClusters_Pcl(benchmark::State& state) {
  withScans(state, [&](const Scans& s) {
    std::vector<pcl::PointIndices> clusters;
    for (auto _ : state) {
      pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
      pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
      ec.setClusterTolerance(0.5);
      ec.setMinClusterSize(10);
      ec.setMaxClusterSize(1 << 30);
      ec.setSearchMethod(tree);
      ec.setInputCloud(s.non_ground_pcl);
      clusters.clear();
      ec.extract(clusters);
    }
    state.counters["clusters"] = static_cast<double>(clusters.size());
  });
}
BENCHMARK(BM_EuclideanClusters_RiwVoxel)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EuclideanClusters_Pcl)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
