#pragma once
// The association step of LOAM's scan-to-map registration (Zhang & Singh 2014, Sec. VI): each
// edge point, moved into the map by the current pose, is matched to a line and each planar point
// to a plane fitted by PCA to its k nearest map points within the association gate.
#include <riw/core/se3.hpp>
#include <riw/slam/lidar/local_map.hpp>
#include <riw/slam/lidar/registration.hpp>

#include <Eigen/Core>
#include <vector>

namespace riw::slam::lidar {

struct EdgeMatch {
  bool ok = false;
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();  // two points on the map line
};
struct PlaneMatch {
  bool ok = false;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // map plane n . x + offset = 0
  double offset = 0;
};

/// One match slot per feature point (sensor frame, deskewed), in point order; `ok` false where
/// the point has fewer than k map neighbours within the gate or they fit no line / plane.
struct Correspondences {
  std::vector<EdgeMatch> edges;
  std::vector<PlaneMatch> planes;
  int numEdges() const;
  int numPlanes() const;
};

/// Associates (in parallel) the points at T_map_sensor = `pose` with the map, the k-th
/// neighbour at most `gate` metres away (k = config.neighbours, clamped to [3, 16]).
Correspondences associate(const std::vector<Eigen::Vector3d>& edge_points,
                          const std::vector<Eigen::Vector3d>& plane_points, const SE3& pose, const LocalMap& map,
                          double gate, const RegistrationConfig& config);

}  // namespace riw::slam::lidar
