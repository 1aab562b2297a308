#pragma once
// A static 3-D k-d tree for k-nearest-neighbour queries on map points (Friedman, Bentley &
// Finkel 1977): median split on the widest axis, small leaves, branch-and-bound search.
// Built once per map update; queries are const and thread-safe.
#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <vector>

namespace riw::slam::lidar {

class KdTree {
 public:
  KdTree() = default;
  explicit KdTree(std::vector<Eigen::Vector3f> points, int leaf_size = 8) { build(std::move(points), leaf_size); }

  void build(std::vector<Eigen::Vector3f> points, int leaf_size = 8);
  size_t size() const { return points_.size(); }
  bool empty() const { return points_.empty(); }
  const std::vector<Eigen::Vector3f>& points() const { return points_; }

  /// Up to k nearest points with squared distance <= max_sq_dist, nearest first. Writes point
  /// indices and squared distances (arrays of at least k) and returns how many were found.
  int knn(const Eigen::Vector3f& query, int k, uint32_t* indices, float* sq_dists,
          float max_sq_dist = std::numeric_limits<float>::infinity()) const;

 private:
  struct Node {
    float split = 0;
    int8_t axis = -1;        // -1: leaf
    uint32_t begin = 0, end = 0;  // leaf: range in order_
    uint32_t left = 0, right = 0;  // inner: children
  };
  uint32_t buildNode(uint32_t begin, uint32_t end, int leaf_size);
  struct Heap;
  void search(uint32_t node, const Eigen::Vector3f& q, Heap& heap) const;

  std::vector<Eigen::Vector3f> points_;
  std::vector<uint32_t> order_;
  std::vector<Node> nodes_;
};

}  // namespace riw::slam::lidar
