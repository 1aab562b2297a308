#include <riw/lidar_motion/scan_alignment.hpp>
#include <riw/slam/lidar/voxel_filter.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>

namespace riw::lidar_motion {

std::vector<Eigen::Vector3f> usablePoints(const PointCloud& scan, double min_range, double max_range, double voxel) {
  // The range band inside the downsampling, not a filtered copy first: a fresh 1.4 MB buffer a
  // keyframe cost more in page faults than the downsampling itself.
  return slam::lidar::voxelDownsample(scan.xyz, voxel, min_range, max_range);
}

AlignmentTarget::AlignmentTarget(const PointCloud& target, const ScanAlignmentConfig& config) : config_(config) {
  tree_.build(usablePoints(target, config.min_range, config.max_range, config.target_voxel));
  normals_.assign(tree_.size(), Eigen::Vector3f::Zero());
  fitted_.assign(tree_.size(), 0);
}

const Eigen::Vector3f& AlignmentTarget::normal(uint32_t j) const {
  if (fitted_[j]) return normals_[j];
  fitted_[j] = 1;
  const std::vector<Eigen::Vector3f>& pts = tree_.points();
  const int k = std::max(3, config_.normal_neighbours);
  std::vector<uint32_t> idx(k);
  std::vector<float> d2(k);
  const float gate = static_cast<float>(16.0 * config_.target_voxel * config_.target_voxel);
  const int n = tree_.knn(pts[j], k, idx.data(), d2.data(), gate);
  if (n < 5) return normals_[j];
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int m = 0; m < n; ++m) mean += pts[idx[m]].cast<double>();
  mean /= n;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int m = 0; m < n; ++m) {
    const Eigen::Vector3d d = pts[idx[m]].cast<double>() - mean;
    cov += d * d.transpose();
  }
  cov /= n;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  // The smallest eigenvalue is the plane's mean squared thickness.
  if (eig.eigenvalues()(0) <= config_.max_plane_thickness * config_.max_plane_thickness)
    normals_[j] = eig.eigenvectors().col(0).cast<float>();
  return normals_[j];
}

void PointToPlaneSystem::add(const Eigen::Vector3d& q, const Eigen::Vector3d& p, const Eigen::Vector3d& n, double huber) {
  const double r = n.dot(q - p);
  // Left perturbation T <- exp(xi) T: d r / d xi = [n^T, (q x n)^T].
  Eigen::Matrix<double, 6, 1> J;
  J << n, q.cross(n);
  const double w = std::abs(r) <= huber ? 1.0 : huber / std::abs(r);
  H += w * J * J.transpose();
  g += w * J * r;
  ++matches;
  sum_sq += r * r;
}

ScanAlignment AlignmentTarget::align(const PointCloud& source, const SE3& initial) const {
  const ScanAlignmentConfig& config = config_;
  const std::vector<Eigen::Vector3f> src = usablePoints(source, config.min_range, config.max_range, config.source_voxel);
  if (src.size() < config.min_matches || tree_.size() < config.min_matches) {
    ScanAlignment out;
    out.T_target_source = initial;
    return out;
  }
  return iteratePointToPlane(initial, config, [&](const SE3& T, double gate, PointToPlaneSystem& system) {
    const float gate_sq = static_cast<float>(gate * gate);
    const Eigen::Matrix3d R = T.rotation();
    const Eigen::Vector3d t = T.translation();
    for (const Eigen::Vector3f& p : src) {
      const Eigen::Vector3d q = R * p.cast<double>() + t;
      uint32_t j = 0;
      float d2 = 0;
      if (tree_.knn(q.cast<float>(), 1, &j, &d2, gate_sq) < 1) continue;
      const Eigen::Vector3f& n = normal(j);
      if (n.isZero()) continue;
      system.add(q, tree_.points()[j].cast<double>(), n.cast<double>(), config.huber);
    }
  });
}

ScanAlignment alignScans(const PointCloud& source, const PointCloud& target, const SE3& initial,
                         const ScanAlignmentConfig& config) {
  return AlignmentTarget(target, config).align(source, initial);
}

}  // namespace riw::lidar_motion
