#include <riw/slam/lidar/kd_tree.hpp>
#include <riw/slam/lidar/local_map.hpp>
#include <riw/slam/lidar/voxel_filter.hpp>

#include <spdlog/spdlog.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <unordered_map>

namespace riw::slam::lidar {

struct LocalMap::Layer {
  VoxelMapConfig config;
  std::unordered_map<uint64_t, std::vector<Eigen::Vector3f>> voxels;
  KdTree main, recent;                   // main: all points at the last rebuild; recent: since
  std::vector<Eigen::Vector3f> pending;  // points accepted since the last rebuild

  /// Adds points to their voxels; the accepted ones go to `pending`.
  void add(const std::vector<Eigen::Vector3f>& points) {
    const float inv = static_cast<float>(1.0 / config.voxel_size);
    const float spacing_sq = static_cast<float>(config.min_point_spacing * config.min_point_spacing);
    for (const Eigen::Vector3f& p : points) {
      std::vector<Eigen::Vector3f>& voxel = voxels[voxelKey(p, inv)];
      if (static_cast<int>(voxel.size()) >= config.max_points_per_voxel) continue;
      const bool crowded = std::any_of(voxel.begin(), voxel.end(),
                                       [&](const Eigen::Vector3f& q) { return (q - p).squaredNorm() < spacing_sq; });
      if (crowded) continue;
      voxel.push_back(p);
      pending.push_back(p);
    }
  }
  void prune(const Eigen::Vector3f& position, float max_distance) {
    const float max_sq = max_distance * max_distance;
    for (auto it = voxels.begin(); it != voxels.end();) {
      if (it->second.empty() || (it->second.front() - position).squaredNorm() > max_sq)
        it = voxels.erase(it);
      else
        ++it;
    }
  }
  void rebuildMain() {
    std::vector<Eigen::Vector3f> all;
    for (const auto& [key, voxel] : voxels) all.insert(all.end(), voxel.begin(), voxel.end());
    main.build(std::move(all));
    pending.clear();
    recent = KdTree();
  }
  void rebuildRecent() { recent.build(pending); }
};

LocalMap::LocalMap(const LocalMapConfig& config)
    : config_(config), edges_(std::make_unique<Layer>()), planes_(std::make_unique<Layer>()) {
  edges_->config = config.edges;
  planes_->config = config.planes;
}
LocalMap::~LocalMap() = default;
LocalMap::LocalMap(LocalMap&&) noexcept = default;
LocalMap& LocalMap::operator=(LocalMap&&) noexcept = default;

void LocalMap::insert(const std::vector<Eigen::Vector3f>& edges, const std::vector<Eigen::Vector3f>& planes,
                      const Eigen::Vector3d& position) {
  const bool rebuild = insertions_++ % std::max(1, config_.rebuild_every) == 0;
  const Eigen::Vector3f centre = position.cast<float>();
  const float max_distance = static_cast<float>(config_.max_distance);
  auto update = [&](Layer& l, const std::vector<Eigen::Vector3f>& points) {
    l.add(points);
    if (rebuild) {
      l.prune(centre, max_distance);
      l.rebuildMain();
    } else {
      l.rebuildRecent();
    }
  };
  tbb::parallel_invoke([&] { update(*edges_, edges); }, [&] { update(*planes_, planes); });
  spdlog::trace("local map: {} + {} edge points, {} + {} plane points{}", edges_->main.size(), edges_->recent.size(),
                planes_->main.size(), planes_->recent.size(), rebuild ? " (rebuilt)" : "");
}

void LocalMap::clear() {
  for (Layer* l : {edges_.get(), planes_.get()}) {
    l->voxels.clear();
    l->pending.clear();
    l->main = KdTree();
    l->recent = KdTree();
  }
  insertions_ = 0;
}

size_t LocalMap::size(MapLayer which) const {
  const Layer& l = layer(which);
  return l.main.size() + l.recent.size();
}

int LocalMap::nearest(MapLayer which, const Eigen::Vector3f& query, int k, Eigen::Vector3f* out,
                      float max_sq_dist) const {
  constexpr int kMax = 16;
  k = std::min(k, kMax);
  const Layer& l = layer(which);
  uint32_t ia[kMax], ib[kMax];
  float da[kMax], db[kMax];
  const int na = l.main.knn(query, k, ia, da, max_sq_dist);
  const int nb = l.recent.knn(query, k, ib, db, max_sq_dist);
  // Merge the two sorted lists.
  int a = 0, b = 0, n = 0;
  while (n < k && (a < na || b < nb)) {
    if (b >= nb || (a < na && da[a] <= db[b]))
      out[n++] = l.main.points()[ia[a++]];
    else
      out[n++] = l.recent.points()[ib[b++]];
  }
  return n;
}

}  // namespace riw::slam::lidar
