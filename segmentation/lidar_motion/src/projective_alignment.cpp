#include <riw/lidar_motion/projective_alignment.hpp>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <limits>

namespace riw::lidar_motion {

NeighbourImage::NeighbourImage(const slam::RangeImageGeometry& geometry, ProjectiveAlignmentConfig config)
    : config_(config), ranges_(geometry) {
  const size_t pixels = static_cast<size_t>(ranges_.width()) * static_cast<size_t>(ranges_.height());
  vertex_.assign(pixels, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  normals_.assign(pixels, Eigen::Vector3f::Zero());
  fitted_.assign(pixels, 0);
}

NeighbourImage::NeighbourImage(const PointCloud& scan, const slam::RangeImageGeometry& geometry,
                               ProjectiveAlignmentConfig config)
    : NeighbourImage(geometry, config) {
  reset(scan);
}

void NeighbourImage::reset(const PointCloud& scan) {
  if (scan_) {
    ranges_.clear();
    std::fill(vertex_.begin(), vertex_.end(), Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
    std::fill(fitted_.begin(), fitted_.end(), uint8_t{0});
  }
  scan_ = &scan;
  nearest_.reset();
  for (const Eigen::Vector3f& p : scan.xyz) {
    if (!p.allFinite()) continue;
    const auto px = ranges_.project(p);
    if (px && ranges_.addAt(*px)) vertex_[ranges_.pixelId(px->row, px->col)] = p;
  }
}

const slam::SphericalRangeImage& NeighbourImage::nearestRanges(int half_window) const {
  if (!nearest_ || nearest_->first != half_window) nearest_.emplace(half_window, ranges_.minFiltered(half_window));
  return nearest_->second;
}

int64_t NeighbourImage::nearestAround(const Eigen::Vector3f& q, float max_sq_dist) const {
  const auto px = ranges_.project(q);
  if (!px) return -1;
  int64_t best = -1;
  float best_sq = max_sq_dist;
  const int w = ranges_.width();
  for (int r = std::max(0, px->row - config_.search_half_rows);
       r <= std::min(ranges_.height() - 1, px->row + config_.search_half_rows); ++r)
    for (int dc = -config_.search_half_cols; dc <= config_.search_half_cols; ++dc) {
      int c = px->col + dc;  // the azimuth wraps (half windows are a few pixels)
      if (c < 0) c += w;
      else if (c >= w) c -= w;
      const size_t id = ranges_.pixelId(r, c);
      const float d2 = (vertex_[id] - q).squaredNorm();  // NaN for an empty pixel: never <=
      if (d2 <= best_sq) best_sq = d2, best = static_cast<int64_t>(id);
    }
  return best;
}

const Eigen::Vector3f& NeighbourImage::normal(int64_t pixel, double max_thickness) const {
  const auto id = static_cast<size_t>(pixel);
  if (fitted_[id]) return normals_[id];
  fitted_[id] = 1;
  normals_[id].setZero();
  const int w = ranges_.width();
  const int row = static_cast<int>(id / static_cast<size_t>(w)), col = static_cast<int>(id % static_cast<size_t>(w));
  const Eigen::Vector3f centre = pointAt(pixel);
  const float radius_sq = static_cast<float>(config_.plane_radius * config_.plane_radius);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
  size_t n = 0;
  for (int r = std::max(0, row - config_.plane_half_rows); r <= std::min(ranges_.height() - 1, row + config_.plane_half_rows); ++r)
    for (int dc = -config_.plane_half_cols; dc <= config_.plane_half_cols; ++dc) {
      const Eigen::Vector3f& p = vertex_[ranges_.pixelId(r, (col + dc + w) % w)];
      if (!((p - centre).squaredNorm() <= radius_sq)) continue;  // also skips empty pixels (NaN)
      const Eigen::Vector3d d = (p - centre).cast<double>();  // centred on the pixel's point for precision
      sum += d;
      outer += d * d.transpose();
      ++n;
    }
  if (n < config_.min_plane_points) return normals_[id];
  const Eigen::Vector3d mean = sum / static_cast<double>(n);
  const Eigen::Matrix3d cov = outer / static_cast<double>(n) - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(cov);
  const Eigen::Vector3d lambda = eig.eigenvalues();  // ascending
  // A thin neighbourhood spread in two directions; points along one ring give no plane.
  if (lambda(0) <= max_thickness * max_thickness && lambda(1) >= config_.min_spread_ratio * lambda(0) &&
      lambda(1) >= config_.min_plane_spread * config_.min_plane_spread)
    normals_[id] = eig.eigenvectors().col(0).cast<float>().normalized();
  return normals_[id];
}

ScanAlignment alignToImage(const std::vector<Eigen::Vector3f>& source, const NeighbourImage& target, const SE3& initial,
                           const ScanAlignmentConfig& config, std::optional<int> iterations) {
  if (source.size() < config.min_matches) {
    ScanAlignment out;
    out.T_target_source = initial;
    return out;
  }
  ScanAlignmentConfig c = config;
  c.max_iterations = iterations.value_or(target.config().max_iterations);
  return iteratePointToPlane(initial, c, [&](const SE3& T, double gate, PointToPlaneSystem& system) {
    const float gate_sq = static_cast<float>(gate * gate);
    const Eigen::Matrix3f R = T.rotation().cast<float>();
    const Eigen::Vector3f t = T.translation().cast<float>();
    for (const Eigen::Vector3f& p : source) {
      const Eigen::Vector3f q = R * p + t;
      const int64_t pixel = target.nearestAround(q, gate_sq);
      if (pixel < 0) continue;
      const Eigen::Vector3f& n = target.normal(pixel, config.max_plane_thickness);
      if (n.isZero()) continue;
      system.add(q.cast<double>(), target.pointAt(pixel).cast<double>(), n.cast<double>(), config.huber);
    }
  });
}

}  // namespace riw::lidar_motion
