#include <riw/core/error.hpp>
#include <riw/slam/lidar/ground_statistics.hpp>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace riw::slam {

GroundConfig GroundStatsConfig::defaultCandidates() {
  GroundConfig c;
  c.max_ground_z = 1.0;       // the per-cell tilt test rejects walls; slopes may rise above -1 m
  c.height_threshold = 0.3;  // a 3 % grade rises 9 cm across the 2-cell window, noise adds more
  c.max_range = 50.0;
  return c;
}

namespace {

struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit, z >= 0
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  double distance(const Eigen::Vector3f& p) const { return normal.dot(p.cast<double>() - point); }
};

/// Least-squares plane (total least squares: centroid + eigenvector of the smallest
/// eigenvalue of the scatter matrix) through the selected points.
bool fitPlane(const PointCloud& scan, const std::vector<uint32_t>& idx, Plane& out) {
  if (idx.size() < 3) return false;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (uint32_t i : idx) c += scan.xyz[i].cast<double>();
  c /= static_cast<double>(idx.size());
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (uint32_t i : idx) {
    const Eigen::Vector3d d = scan.xyz[i].cast<double>() - c;
    S += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);
  if (es.info() != Eigen::Success) return false;
  Eigen::Vector3d n = es.eigenvectors().col(0);  // eigenvalues ascending
  if (n.z() < 0) n = -n;
  out.normal = n;
  out.point = c;
  return true;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t k = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

uint64_t cellKey(const Eigen::Vector3f& p, double inv_cell) {
  const int64_t x = static_cast<int64_t>(std::floor(p.x() * inv_cell)) + (1 << 20);
  const int64_t y = static_cast<int64_t>(std::floor(p.y() * inv_cell)) + (1 << 20);
  return (static_cast<uint64_t>(x) << 32) | static_cast<uint64_t>(y);
}

}  // namespace

GroundStats groundStatistics(const PointCloud& scan, const GroundStatsConfig& config, std::vector<uint8_t>* flags) {
  if (!(config.cell_size > 0) || !(config.inlier_band > 0) || config.refits < 0)
    throw Error("ground statistics: cell_size and inlier_band must be positive, refits >= 0");
  GroundStats st;
  GroundConfig grid = config.candidates;
  grid.max_range = config.max_range;
  const std::vector<uint8_t> candidate = classifyGround(scan, grid);
  const double inv_cell = 1.0 / config.cell_size;
  const double r2 = config.max_range * config.max_range;
  std::unordered_map<uint64_t, std::vector<uint32_t>> cells;
  if (flags) flags->assign(scan.size(), kNotAnalysed);
  for (size_t i = 0; i < scan.size(); ++i) {
    const Eigen::Vector3f& p = scan.xyz[i];
    if (!p.allFinite() || static_cast<double>(p.x()) * p.x() + static_cast<double>(p.y()) * p.y() > r2) continue;
    ++st.points;
    if (flags) (*flags)[i] = kNotGround;
    if (candidate[i]) cells[cellKey(p, inv_cell)].push_back(static_cast<uint32_t>(i));
  }
  const double cos_tilt = std::cos(config.max_tilt_deg * M_PI / 180.0);
  std::vector<uint32_t> inliers;
  for (const auto& kv : cells) {
    const std::vector<uint32_t>& idx = kv.second;
    if (idx.size() < config.min_cell_points) continue;
    Plane plane;
    if (!fitPlane(scan, idx, plane)) continue;
    for (int it = 0; it <= config.refits; ++it) {
      inliers.clear();
      for (uint32_t i : idx)
        if (std::abs(plane.distance(scan.xyz[i])) <= config.inlier_band) inliers.push_back(i);
      if (it == config.refits || inliers.size() < config.min_cell_points || !fitPlane(scan, inliers, plane)) break;
    }
    if (inliers.size() < config.min_cell_points || plane.normal.z() < cos_tilt) continue;
    double ss = 0;
    for (uint32_t i : inliers) {
      ss += plane.distance(scan.xyz[i]) * plane.distance(scan.xyz[i]);
      if (flags) (*flags)[i] = kGround;
    }
    st.ground_points += inliers.size();
    st.residual_sum_sq += ss;
    st.cell_rms_m.push_back(std::sqrt(ss / static_cast<double>(inliers.size())));
    st.cell_tilt_deg.push_back(std::acos(std::min(1.0, plane.normal.z())) * 180.0 / M_PI);
  }
  st.cells = st.cell_rms_m.size();
  st.ground_share = st.points ? static_cast<double>(st.ground_points) / static_cast<double>(st.points) : 0.0;
  st.residual_rms_m = st.ground_points ? std::sqrt(st.residual_sum_sq / static_cast<double>(st.ground_points)) : 0.0;
  st.cell_rms_median_m = median(st.cell_rms_m);
  st.tilt_median_deg = median(st.cell_tilt_deg);
  return st;
}

GroundStats combineGroundStatistics(const std::vector<GroundStats>& frames) {
  GroundStats all;
  for (const GroundStats& f : frames) {
    all.points += f.points;
    all.ground_points += f.ground_points;
    all.cells += f.cells;
    all.residual_sum_sq += f.residual_sum_sq;
    all.cell_rms_m.insert(all.cell_rms_m.end(), f.cell_rms_m.begin(), f.cell_rms_m.end());
    all.cell_tilt_deg.insert(all.cell_tilt_deg.end(), f.cell_tilt_deg.begin(), f.cell_tilt_deg.end());
  }
  all.ground_share = all.points ? static_cast<double>(all.ground_points) / static_cast<double>(all.points) : 0.0;
  all.residual_rms_m = all.ground_points ? std::sqrt(all.residual_sum_sq / static_cast<double>(all.ground_points)) : 0.0;
  all.cell_rms_median_m = median(all.cell_rms_m);
  all.tilt_median_deg = median(all.cell_tilt_deg);
  return all;
}

}  // namespace riw::slam
