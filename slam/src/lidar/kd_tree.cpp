#include <riw/slam/lidar/kd_tree.hpp>

#include <algorithm>
#include <numeric>

namespace riw::slam::lidar {

/// The k best candidates so far, sorted ascending by squared distance (k is small: <= 16).
struct KdTree::Heap {
  int k = 0, count = 0;
  uint32_t* idx = nullptr;
  float* dist = nullptr;
  float bound = 0;  // current worst acceptable squared distance
  void offer(uint32_t i, float d) {
    if (d > bound) return;
    int pos = count < k ? count++ : k - 1;
    while (pos > 0 && dist[pos - 1] > d) {
      dist[pos] = dist[pos - 1];
      idx[pos] = idx[pos - 1];
      --pos;
    }
    dist[pos] = d;
    idx[pos] = i;
    if (count == k) bound = std::min(bound, dist[k - 1]);
  }
};

void KdTree::build(std::vector<Eigen::Vector3f> points, int leaf_size) {
  points_ = std::move(points);
  order_.resize(points_.size());
  std::iota(order_.begin(), order_.end(), 0u);
  nodes_.clear();
  if (points_.empty()) return;
  nodes_.reserve(2 * points_.size() / std::max(1, leaf_size) + 2);
  buildNode(0, static_cast<uint32_t>(points_.size()), std::max(1, leaf_size));
}

uint32_t KdTree::buildNode(uint32_t begin, uint32_t end, int leaf_size) {
  const uint32_t id = static_cast<uint32_t>(nodes_.size());
  nodes_.emplace_back();
  if (end - begin <= static_cast<uint32_t>(leaf_size)) {
    nodes_[id].begin = begin;
    nodes_[id].end = end;
    return id;
  }
  Eigen::Vector3f lo = points_[order_[begin]], hi = lo;
  for (uint32_t i = begin + 1; i < end; ++i) {
    lo = lo.cwiseMin(points_[order_[i]]);
    hi = hi.cwiseMax(points_[order_[i]]);
  }
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  const uint32_t mid = begin + (end - begin) / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                   [&](uint32_t a, uint32_t b) { return points_[a][axis] < points_[b][axis]; });
  const float split = points_[order_[mid]][axis];
  const uint32_t left = buildNode(begin, mid, leaf_size);
  const uint32_t right = buildNode(mid, end, leaf_size);
  Node& node = nodes_[id];
  node.axis = static_cast<int8_t>(axis);
  node.split = split;
  node.left = left;
  node.right = right;
  return id;
}

void KdTree::search(uint32_t id, const Eigen::Vector3f& q, Heap& heap) const {
  const Node& node = nodes_[id];
  if (node.axis < 0) {
    for (uint32_t i = node.begin; i < node.end; ++i) {
      const uint32_t p = order_[i];
      heap.offer(p, (points_[p] - q).squaredNorm());
    }
    return;
  }
  const float diff = q[node.axis] - node.split;
  const uint32_t near = diff < 0 ? node.left : node.right;
  const uint32_t far = diff < 0 ? node.right : node.left;
  search(near, q, heap);
  if (diff * diff <= heap.bound) search(far, q, heap);
}

int KdTree::knn(const Eigen::Vector3f& query, int k, uint32_t* indices, float* sq_dists, float max_sq_dist) const {
  if (nodes_.empty() || k <= 0) return 0;
  Heap heap;
  heap.k = k;
  heap.idx = indices;
  heap.dist = sq_dists;
  heap.bound = max_sq_dist;
  search(0, query, heap);
  return heap.count;
}

}  // namespace riw::slam::lidar
