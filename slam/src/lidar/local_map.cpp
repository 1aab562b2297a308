#include <riw/slam/lidar/local_map.hpp>
#include <riw/slam/lidar/voxel_filter.hpp>

#include <tbb/parallel_invoke.h>

#include <unordered_map>

namespace riw::slam::lidar {

struct LocalMap::VoxelGrid {
  VoxelMapConfig config;
  std::unordered_map<uint64_t, std::vector<Eigen::Vector3f>> voxels;

  void add(const std::vector<Eigen::Vector3f>& points) {
    const float inv = static_cast<float>(1.0 / config.voxel_size);
    const float spacing_sq = static_cast<float>(config.min_point_spacing * config.min_point_spacing);
    for (const Eigen::Vector3f& p : points) {
      std::vector<Eigen::Vector3f>& voxel = voxels[voxelKey(p, inv)];
      if (static_cast<int>(voxel.size()) >= config.max_points_per_voxel) continue;
      bool crowded = false;
      for (const Eigen::Vector3f& q : voxel)
        if ((q - p).squaredNorm() < spacing_sq) {
          crowded = true;
          break;
        }
      if (!crowded) voxel.push_back(p);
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
  std::vector<Eigen::Vector3f> points() const {
    std::vector<Eigen::Vector3f> out;
    for (const auto& [key, voxel] : voxels) out.insert(out.end(), voxel.begin(), voxel.end());
    return out;
  }
};

LocalMap::LocalMap(const LocalMapConfig& config)
    : config_(config), edge_grid_(std::make_unique<VoxelGrid>()), plane_grid_(std::make_unique<VoxelGrid>()) {
  edge_grid_->config = config.edges;
  plane_grid_->config = config.planes;
}
LocalMap::~LocalMap() = default;
LocalMap::LocalMap(LocalMap&&) noexcept = default;
LocalMap& LocalMap::operator=(LocalMap&&) noexcept = default;

void LocalMap::insert(const std::vector<Eigen::Vector3f>& edges, const std::vector<Eigen::Vector3f>& planes,
                      const Eigen::Vector3d& position) {
  edge_grid_->add(edges);
  plane_grid_->add(planes);
  const Eigen::Vector3f centre = position.cast<float>();
  const float max_distance = static_cast<float>(config_.max_distance);
  edge_grid_->prune(centre, max_distance);
  plane_grid_->prune(centre, max_distance);
  tbb::parallel_invoke([&] { edge_tree_.build(edge_grid_->points()); },
                       [&] { plane_tree_.build(plane_grid_->points()); });
}

void LocalMap::clear() {
  edge_grid_->voxels.clear();
  plane_grid_->voxels.clear();
  edge_tree_ = KdTree();
  plane_tree_ = KdTree();
}

}  // namespace riw::slam::lidar
