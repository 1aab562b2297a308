#include <riw/slam/pipeline/motion_bootstrap.hpp>
#include <riw/slam/visual/direct_alignment.hpp>
#include <riw/slam/visual/image_pyramid.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <tuple>

namespace riw::slam {

std::vector<BootstrapCandidate> lidarBootstrapCandidates(const lidar::LidarOdometryConfig& config,
                                                         const PointCloud& scan0, const PointCloud& scan1) {
  std::vector<double> starts = config.initial_forward_motions;
  if (starts.empty()) starts.push_back(0.0);
  std::vector<BootstrapCandidate> candidates;
  for (double start : starts) {
    lidar::LidarOdometryConfig single = config;
    single.initial_forward_motions = {start};
    lidar::LidarOdometry scan_to_scan(single);
    scan_to_scan.process(scan0);
    const lidar::LidarFrameResult r = scan_to_scan.process(scan1);
    if (!r.converged) continue;
    const bool known = std::any_of(candidates.begin(), candidates.end(), [&](const BootstrapCandidate& c) {
      return (c.T_velo0_velo1.translation() - r.pose.translation()).norm() < 0.1;
    });
    if (!known) candidates.push_back({r.pose, static_cast<size_t>(std::max(0, r.inliers)), 0.0});
  }
  return candidates;
}

double scorePhotometrically(const visual::DirectTracker& tracker, const cv::Mat& image1, const SE3& T_velo_cam,
                            const SE3& T_velo0_velo1) {
  const visual::Keyframe& kf = tracker.keyframe();
  const visual::DirectTrackerConfig& config = tracker.config();
  const visual::ImagePyramid pyramid(image1, config.pyramid_levels);
  const SE3 T_cur_kf_guess = (T_velo0_velo1 * T_velo_cam).inverse() * kf.T_world_kf;
  visual::DirectAlignmentConfig fine = config.alignment;
  fine.coarsest_level = std::min(2, pyramid.levels() - 1);
  fine.finest_level = 0;
  const visual::AlignmentReference ref{&kf.points, SE3(), visual::AffineBrightness{}};
  const visual::AlignmentResult a = visual::alignDirect(pyramid, tracker.camera(), {ref}, T_cur_kf_guess, fine);
  if (!a.T_cur_anchor.matrix().allFinite()) return 0;
  // The candidate must keep its own basin: a result far from it supports another candidate.
  if ((a.T_cur_anchor.inverse().translation() - T_cur_kf_guess.inverse().translation()).norm() > 0.5) return 0;
  // Inliers at the base threshold: alignDirect may have widened its cutoff for a poor start.
  visual::ResidualWeighting weighting;
  weighting.loss = fine.loss;
  weighting.huber_threshold = fine.huber_threshold;
  weighting.t_dof = fine.t_dof;
  weighting.cutoff = fine.outlier_threshold;
  const visual::NormalEquations ne =
      visual::accumulateNormalEquations(pyramid, tracker.camera(), 0, kf.points, a.T_cur_anchor, a.affine.front(),
                                        weighting, fine.min_depth, fine.min_pattern_inliers);
  if (ne.stats.visible == 0) return 0;
  return static_cast<double>(ne.stats.inliers) / static_cast<double>(ne.stats.visible);
}

std::optional<BootstrapCandidate> pickBootstrapCandidate(std::vector<BootstrapCandidate> candidates) {
  if (candidates.empty()) return std::nullopt;
  for (const BootstrapCandidate& c : candidates)
    spdlog::debug("motion bootstrap: candidate ({:.3f}, {:.3f}, {:.3f}): {} LiDAR inliers, {:.1f} % photometric inliers",
                  c.T_velo0_velo1.translation().x(), c.T_velo0_velo1.translation().y(),
                  c.T_velo0_velo1.translation().z(), c.lidar_inliers, 100.0 * c.photometric_inlier_ratio);
  return *std::max_element(candidates.begin(), candidates.end(), [](const auto& a, const auto& b) {
    return std::tie(a.photometric_inlier_ratio, a.lidar_inliers) < std::tie(b.photometric_inlier_ratio, b.lidar_inliers);
  });
}

}  // namespace riw::slam
