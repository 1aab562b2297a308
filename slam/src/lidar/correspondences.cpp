#include <riw/slam/lidar/correspondences.hpp>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <algorithm>

namespace riw::slam::lidar {
namespace {

constexpr int kMaxNeighbours = 16;

struct Covariance {
  Eigen::Vector3d mean;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;  // eigenvalues ascending
};

Covariance covarianceOf(const std::vector<Eigen::Vector3d>& points) {
  Covariance c;
  c.mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) c.mean += p;
  c.mean /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) cov += (p - c.mean) * (p - c.mean).transpose();
  c.eigen.computeDirect(cov / static_cast<double>(points.size()));
  return c;
}

/// Calls store(i, neighbours) for each point, neighbours null when fewer than k lie within the gate.
template <typename Store>
void forEachNeighbourhood(MapLayer layer, const std::vector<Eigen::Vector3d>& pts, const SE3& pose,
                          const LocalMap& map, int k, float gate_sq, Store&& store) {
  tbb::parallel_for(tbb::blocked_range<size_t>(0, pts.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
    Eigen::Vector3f found[kMaxNeighbours];
    std::vector<Eigen::Vector3d> neighbours(k);
    for (size_t i = r.begin(); i != r.end(); ++i) {
      const Eigen::Vector3d q = pose * pts[i];
      if (map.nearest(layer, q.cast<float>(), k, found, gate_sq) < k) {
        store(i, nullptr);
        continue;
      }
      for (int j = 0; j < k; ++j) neighbours[j] = found[j].cast<double>();
      store(i, &neighbours);
    }
  });
}

}  // namespace

LineFit fitLine(const std::vector<Eigen::Vector3d>& points, double eigen_ratio) {
  LineFit fit;
  if (points.size() < 2) return fit;
  const Covariance c = covarianceOf(points);
  const Eigen::Vector3d lambda = c.eigen.eigenvalues();
  if (!(lambda[2] > eigen_ratio * lambda[1])) return fit;
  const Eigen::Vector3d direction = c.eigen.eigenvectors().col(2);
  fit.a = c.mean + 0.1 * direction;
  fit.b = c.mean - 0.1 * direction;
  fit.ok = true;
  return fit;
}

PlaneFit fitPlane(const std::vector<Eigen::Vector3d>& points, double max_deviation, double min_spread) {
  PlaneFit fit;
  if (points.size() < 3) return fit;
  const Covariance c = covarianceOf(points);
  fit.normal = c.eigen.eigenvectors().col(0);
  fit.offset = -fit.normal.dot(c.mean);
  for (const auto& p : points)
    if (std::abs(fit.normal.dot(p) + fit.offset) > max_deviation) return fit;
  // Degenerate (collinear) neighbourhoods have no defined normal.
  const Eigen::Vector3d lambda = c.eigen.eigenvalues();
  if (!(lambda[1] > 1e-6) || !(lambda[1] > min_spread * lambda[2])) return fit;
  fit.ok = true;
  return fit;
}

int Correspondences::numEdges() const {
  return static_cast<int>(std::count_if(edges.begin(), edges.end(), [](const EdgeMatch& m) { return m.ok; }));
}
int Correspondences::numPlanes() const {
  return static_cast<int>(std::count_if(planes.begin(), planes.end(), [](const PlaneMatch& m) { return m.ok; }));
}

Correspondences associate(const std::vector<Eigen::Vector3d>& edge_points,
                          const std::vector<Eigen::Vector3d>& plane_points, const SE3& pose, const LocalMap& map,
                          double gate, const RegistrationConfig& config) {
  const int k = std::clamp(config.neighbours, 3, kMaxNeighbours);
  const float gate_sq = static_cast<float>(gate * gate);
  Correspondences c;
  c.edges.resize(edge_points.size());
  c.planes.resize(plane_points.size());
  forEachNeighbourhood(MapLayer::Edges, edge_points, pose, map, k, gate_sq,
                       [&](size_t i, const std::vector<Eigen::Vector3d>* nb) {
                         EdgeMatch m;
                         if (nb) {
                           const LineFit line = fitLine(*nb, config.line_eigen_ratio);
                           m.ok = line.ok, m.a = line.a, m.b = line.b;
                         }
                         c.edges[i] = m;
                       });
  forEachNeighbourhood(MapLayer::Planes, plane_points, pose, map, k, gate_sq,
                       [&](size_t i, const std::vector<Eigen::Vector3d>* nb) {
                         PlaneMatch m;
                         if (nb) {
                           const PlaneFit plane = fitPlane(*nb, config.plane_max_deviation, config.plane_min_spread);
                           m.ok = plane.ok, m.normal = plane.normal, m.offset = plane.offset;
                         }
                         c.planes[i] = m;
                       });
  return c;
}

}  // namespace riw::slam::lidar
