#pragma once
// LOAM feature extraction (Zhang & Singh, "LOAM: Lidar Odometry and Mapping in Real-time",
// RSS 2014, Sec. V-A): the smoothness c of Eq. (1) over the neighbours on each side of a point
// on its ring, sectors per ring with a cap of sharp (edge) and flat (planar) points each,
// neighbour suppression, and rejection of occluded and beam-parallel points (Fig. 4).
#include <riw/slam/lidar/preprocess.hpp>

#include <Eigen/Core>
#include <vector>

namespace riw::slam::lidar {

struct FeatureConfig {
  int neighbours = 5;              // points on each side used for the smoothness
  int sectors = 6;                 // sectors per ring, each with its own caps
  int max_sharp = 2;               // per sector: the sharpest (odometry edges)
  int max_less_sharp = 10;         // per sector: edges used for mapping (A-LOAM: 20)
  int max_flat = 4;                // per sector: the flattest (odometry planes)
  double edge_threshold = 0.1;     // c above this may be an edge (m^2, see smoothness())
  double plane_threshold = 0.1;    // c below this may be planar
  double suppress_sq_dist = 0.05;  // neighbours closer than this (m^2) to a pick are suppressed
  double occlusion_sq_gap = 0.1;   // squared gap between ring neighbours that flags occlusion
  double occlusion_ratio = 0.1;    // ... when the depth-normalised gap is below this
  double parallel_ratio = 0.0002;  // beam-parallel: both gaps^2 > ratio * range^2
  double less_flat_voxel = 0.2;    // m; voxel filter of the less-flat set (0 = keep all)
};

/// Feature points with their sweep time (for deskewing after extraction).
struct FeatureSet {
  std::vector<Eigen::Vector3f> points;
  std::vector<float> time;
  size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
  void push(const Eigen::Vector3f& p, float t) {
    points.push_back(p);
    time.push_back(t);
  }
};

struct LoamFeatures {
  FeatureSet sharp, less_sharp;  // less_sharp includes sharp
  FeatureSet flat, less_flat;    // less_flat includes flat (before its voxel filter)
};

/// The smoothness of point i of a ring with k neighbours per side: |sum_j (X_j - X_i)|^2, the
/// squared numerator of Eq. (1) (A-LOAM's form: unnormalised, so thresholds are in m^2).
/// Requires k <= i < n - k.
double smoothness(const Eigen::Vector3f* ring, int i, int k);

/// Extracts features from every ring of the scan.
LoamFeatures extractFeatures(const RingScan& scan, const FeatureConfig& config);

}  // namespace riw::slam::lidar
