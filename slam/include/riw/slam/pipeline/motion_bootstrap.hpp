#pragma once
// The visual-lidar pipeline's first motion estimate (frame 1 relative to frame 0), before any
// motion prior exists. Photometric alignment converges only within a fraction of a metre while a
// car moves up to ~3 m per frame, so the LiDAR registers scan 1 to scan 0 from several forward
// starts (LidarOdometryConfig::initial_forward_motions). Along a featureless highway the
// standstill solution and the right one can score the same number of LiDAR inliers (synthetic
// highway, seed 7, whose guard-rail posts stand 2 m apart while the car moves 2.2 m per frame:
// 2,076 inliers at 0.27 m vs 2,061 at 2.24 m), so the camera decides: each candidate seeds a
// fine-level alignment of image 1 to keyframe 0, and the one under which the largest share of the
// visible keyframe points are photometric inliers wins (there: 76 % vs 90 %). A share, not a
// count: a smaller motion keeps more points in view.
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>
#include <riw/slam/lidar/lidar_odometry.hpp>
#include <riw/slam/visual/direct_tracker.hpp>

#include <optional>
#include <vector>

namespace riw::slam {

struct BootstrapCandidate {
  SE3 T_velo0_velo1;           // LiDAR scan-to-scan result
  size_t lidar_inliers = 0;
  double photometric_inlier_ratio = 0;  // see scorePhotometrically
};

/// One converged scan-to-scan registration per distinct forward start (candidates closer than
/// 0.1 m to an earlier one are merged). Empty when none converged.
std::vector<BootstrapCandidate> lidarBootstrapCandidates(const lidar::LidarOdometryConfig& config,
                                                         const PointCloud& scan0, const PointCloud& scan1);

/// Inliers / visible keyframe points (at the alignment's base outlier threshold, full resolution)
/// after aligning image 1 to the tracker's keyframe (frame 0) from the pose the LiDAR candidate
/// implies, over pyramid levels 0..2 only so that it stays in the candidate's basin. A result that
/// leaves the basin (> 0.5 m from the candidate) scores 0.
double scorePhotometrically(const visual::DirectTracker& tracker, const cv::Mat& image1, const SE3& T_velo_cam,
                            const SE3& T_velo0_velo1);

/// The candidate with the highest photometric inlier ratio (ties: the most LiDAR inliers); nullopt
/// without candidates.
std::optional<BootstrapCandidate> pickBootstrapCandidate(std::vector<BootstrapCandidate> candidates);

}  // namespace riw::slam
