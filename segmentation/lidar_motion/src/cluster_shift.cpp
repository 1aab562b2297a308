#include <riw/lidar_motion/cluster_shift.hpp>
#include <riw/slam/lidar/kd_tree.hpp>
#include <riw/slam/lidar/registration.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace riw::lidar_motion {

namespace {

constexpr int kNormalNeighbours = 10;

/// The normal of the surface through `p`: the PCA plane of its nearest points in `tree` (LOAM's
/// plane fit); zero where they are too few or nearly collinear (no surface to slide on).
Eigen::Vector3f surfaceNormal(const slam::lidar::KdTree& tree, const Eigen::Vector3f& p) {
  uint32_t index[kNormalNeighbours];
  float sq[kNormalNeighbours];
  const int found = tree.knn(p, kNormalNeighbours, index, sq);
  std::vector<Eigen::Vector3d> neighbours;
  neighbours.reserve(static_cast<size_t>(found));
  for (int j = 0; j < found; ++j) neighbours.push_back(tree.points()[index[j]].cast<double>());
  const slam::lidar::PlaneFit plane = slam::lidar::fitPlane(neighbours, std::numeric_limits<double>::infinity());
  return plane.ok ? Eigen::Vector3f(plane.normal.cast<float>()) : Eigen::Vector3f::Zero();
}

}  // namespace

ColumnIndex::ColumnIndex(const PointCloud& scan, double cell_size) : scan_(scan), cell_(cell_size) {
  Eigen::Vector2f lo = Eigen::Vector2f::Constant(std::numeric_limits<float>::max()), hi = -lo;
  for (const Eigen::Vector3f& p : scan.xyz)
    if (p.allFinite()) lo = lo.cwiseMin(p.head<2>()), hi = hi.cwiseMax(p.head<2>());
  if ((hi.array() < lo.array()).any()) return;
  origin_ = lo;
  cols_ = static_cast<int>((hi.x() - lo.x()) / cell_) + 1;
  rows_ = static_cast<int>((hi.y() - lo.y()) / cell_) + 1;
  std::vector<uint32_t> cell_of(scan.size(), UINT32_MAX);
  start_.assign(static_cast<size_t>(cols_) * rows_ + 1, 0);
  for (uint32_t i = 0; i < scan.size(); ++i) {
    const Eigen::Vector3f& p = scan.xyz[i];
    if (!p.allFinite()) continue;
    const int c = static_cast<int>((p.x() - origin_.x()) / cell_), r = static_cast<int>((p.y() - origin_.y()) / cell_);
    cell_of[i] = static_cast<uint32_t>(r * cols_ + c);
    ++start_[cell_of[i] + 1];
  }
  for (size_t k = 1; k < start_.size(); ++k) start_[k] += start_[k - 1];
  points_.resize(start_.back());
  std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
  for (uint32_t i = 0; i < scan.size(); ++i)
    if (cell_of[i] != UINT32_MAX) points_[fill[cell_of[i]]++] = i;
}

std::vector<uint32_t> ColumnIndex::inside(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) const {
  std::vector<uint32_t> out;
  if (cols_ == 0) return out;
  auto cellOf = [&](float v, float o, int n) { return std::clamp(static_cast<int>(std::floor((v - o) / cell_)), 0, n - 1); };
  const int c0 = cellOf(lo.x(), origin_.x(), cols_), c1 = cellOf(hi.x(), origin_.x(), cols_);
  const int r0 = cellOf(lo.y(), origin_.y(), rows_), r1 = cellOf(hi.y(), origin_.y(), rows_);
  for (int r = r0; r <= r1; ++r)
    for (int c = c0; c <= c1; ++c) {
      const size_t cell = static_cast<size_t>(r) * cols_ + c;
      for (uint32_t k = start_[cell]; k < start_[cell + 1]; ++k) {
        const Eigen::Vector3f& p = scan_.xyz[points_[k]];
        if ((p.array() >= lo.array()).all() && (p.array() <= hi.array()).all()) out.push_back(points_[k]);
      }
    }
  return out;
}

ShiftFit fitClusterShift(const PointCloud& scan_t, const std::vector<uint32_t>& cluster, const PointCloud& other,
                         const ColumnIndex& other_index, const SE3& T_other_t, const Eigen::Vector2f& initial,
                         const ClusterShiftConfig& config) {
  ShiftFit fit;
  if (cluster.empty()) return fit;
  const Eigen::Matrix3f R = T_other_t.rotation().cast<float>();
  const Eigen::Vector3f t = T_other_t.translation().cast<float>();
  // The cluster (strided) in the neighbour's frame, and the neighbour's points around it at or
  // above the cluster's lowest point: the ground under a car lies below its lowest non-ground point.
  const size_t stride = std::max<size_t>(1, cluster.size() / std::max<size_t>(1, config.max_cluster_points));
  std::vector<Eigen::Vector3f> source;
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
  for (size_t k = 0; k < cluster.size(); k += stride) {
    source.push_back(R * scan_t.xyz[cluster[k]] + t);
    lo = lo.cwiseMin(source.back()), hi = hi.cwiseMax(source.back());
  }
  const Eigen::Vector3f initial_other = R * Eigen::Vector3f(initial.x(), initial.y(), 0.f);
  const float margin = static_cast<float>(config.search_margin);
  const Eigen::Vector3f pad(margin, margin, 0.f);
  const Eigen::Vector3f box_lo = lo.cwiseMin(lo + initial_other) - pad;
  const Eigen::Vector3f box_hi = hi.cwiseMax(hi + initial_other) + pad + Eigen::Vector3f(0.f, 0.f, 0.3f);
  std::vector<Eigen::Vector3f> target;
  for (uint32_t i : other_index.inside(box_lo, box_hi)) target.push_back(other.xyz[i]);
  if (target.size() < 3) return fit;
  const slam::lidar::KdTree tree(std::move(target));
  // Translation-only point-to-plane ICP in the neighbour's ground plane (Chen & Medioni): the
  // residual of a correspondence is n . (q + d - p), so a cluster slides freely along a flat
  // surface and the damping keeps it where it started there: a wall seen through a window that
  // moves with the ego car does not shift. Gate shrinking each iteration.
  std::vector<Eigen::Vector3f> normals(tree.size(), Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  auto normalOf = [&](uint32_t i) -> const Eigen::Vector3f& {
    if (std::isnan(normals[i].x())) normals[i] = surfaceNormal(tree, tree.points()[i]);
    return normals[i];
  };
  Eigen::Vector2f d = initial_other.head<2>();
  uint32_t index = 0;
  float sq = 0;
  for (int it = 0; it < config.iterations; ++it) {
    const double a = config.iterations > 1 ? static_cast<double>(it) / (config.iterations - 1) : 1.0;
    const float gate = static_cast<float>(config.gate_start + a * (config.gate_end - config.gate_start));
    Eigen::Matrix2d H = Eigen::Matrix2d::Zero();
    Eigen::Vector2d g = Eigen::Vector2d::Zero();
    size_t n = 0;
    for (const Eigen::Vector3f& s : source) {
      const Eigen::Vector3f q = s + Eigen::Vector3f(d.x(), d.y(), 0.f);
      if (tree.knn(q, 1, &index, &sq, gate * gate) != 1) continue;
      const Eigen::Vector3f& normal = normalOf(index);
      const Eigen::Vector2d j = normal.head<2>().cast<double>();
      const double r = normal.dot(q - tree.points()[index]);
      H += j * j.transpose(), g += j * r, ++n;
    }
    if (n < 3) return fit;
    H += config.damping * static_cast<double>(n) * Eigen::Matrix2d::Identity();
    d += (-H.ldlt().solve(g)).cast<float>();
  }
  size_t inliers = 0;
  const float gate_sq = static_cast<float>(config.gate_end * config.gate_end);
  for (const Eigen::Vector3f& s : source)
    inliers += tree.knn(s + Eigen::Vector3f(d.x(), d.y(), 0.f), 1, &index, &sq, gate_sq) == 1;
  fit.inlier_share = static_cast<double>(inliers) / static_cast<double>(source.size());
  fit.converged = fit.inlier_share >= config.min_inlier_share;
  fit.shift = (R.transpose() * Eigen::Vector3f(d.x(), d.y(), 0.f)).head<2>();
  return fit;
}

double shiftObservability(const PointCloud& scan_t, const std::vector<uint32_t>& cluster, const Eigen::Vector2f& direction,
                          size_t max_points) {
  const Eigen::Vector2d u = direction.cast<double>();
  return u.dot(horizontalNormalMoments(scan_t, cluster, max_points) * u);
}

Eigen::Matrix2d horizontalNormalMoments(const PointCloud& scan_t, const std::vector<uint32_t>& cluster, size_t max_points) {
  Eigen::Matrix2d sum = Eigen::Matrix2d::Zero();
  if (cluster.size() < static_cast<size_t>(kNormalNeighbours)) return sum;
  std::vector<Eigen::Vector3f> points;
  points.reserve(cluster.size());
  for (uint32_t i : cluster) points.push_back(scan_t.xyz[i]);
  const slam::lidar::KdTree tree(points);
  const size_t stride = std::max<size_t>(1, cluster.size() / std::max<size_t>(1, max_points));
  size_t n = 0;
  for (size_t k = 0; k < points.size(); k += stride, ++n) {
    const Eigen::Vector2d h = surfaceNormal(tree, points[k]).head<2>().cast<double>();
    sum += h * h.transpose();
  }
  return n ? Eigen::Matrix2d(sum / static_cast<double>(n)) : sum;
}

Eigen::Vector2f fittedVelocity(const std::vector<std::pair<double, Eigen::Vector2f>>& shifts) {
  double tt = 0;
  Eigen::Vector2d td = Eigen::Vector2d::Zero();
  for (const auto& [dt, d] : shifts) tt += dt * dt, td += dt * d.cast<double>();
  return tt > 0 ? Eigen::Vector2f((td / tt).cast<float>()) : Eigen::Vector2f::Zero();
}

std::optional<Eigen::Vector2f> agreedVelocity(const std::vector<std::pair<double, Eigen::Vector2f>>& shifts,
                                              const ClusterShiftConfig& config) {
  if (shifts.size() < config.min_agreeing_fits) return std::nullopt;
  const Eigen::Vector2d v = fittedVelocity(shifts).cast<double>();
  if (v.norm() > config.max_speed) return std::nullopt;
  double reach = 0;
  for (const auto& [dt, d] : shifts) {
    const Eigen::Vector2d predicted = v * dt;
    const double tolerance = std::max(config.residual_tolerance, config.residual_relative * predicted.norm());
    if ((d.cast<double>() - predicted).norm() > tolerance) return std::nullopt;  // one fit against: no agreement
    reach = std::max(reach, predicted.norm());
  }
  if (reach < config.min_displacement) return std::nullopt;
  return v.cast<float>();
}

}  // namespace riw::lidar_motion
