#include "compare_maps.hpp"

#include <riw/slam/map/map_exporter.hpp>
#include <riw/slam/map/point_file_io.hpp>

#include <algorithm>
#include <filesystem>
#include <sstream>

namespace riw::app {

namespace {

/// A map file and the voxel size of its "# riwslam voxel_size S" header comment (0 if absent).
std::pair<PointCloud, double> readMap(const std::string& path) {
  slam::PcdFile file = slam::readPcd(path);
  double voxel = 0;
  for (const std::string& c : file.comments) {
    std::istringstream is(c);
    std::string a, b;
    double v = 0;
    if (is >> a >> b >> v && a == "riwslam" && b == "voxel_size" && v > 0) voxel = v;
  }
  return {std::move(file.cloud), voxel};
}

/// The points of a scan that project into camera 2's image (what an image segmenter sees).
PointCloud inCameraView(const PointCloud& scan, const KittiCalibration& calib, const cv::Size& image) {
  PointCloud out;
  for (size_t i = 0; i < scan.size(); ++i) {
    const auto uv = calib.projectVelodyne(2, scan.xyz[i].cast<double>());
    if (uv && uv->x() >= 0 && uv->y() >= 0 && uv->x() < image.width && uv->y() < image.height) out.push(scan, i);
  }
  return out;
}

/// The ground truth of the fused scans; with a non-empty `camera_view`, only the points inside
/// camera 2's image of that size.
slam::GroundTruthMap groundTruthAtEstimate(const FusedScans& fused, const KittiCalibration& calib,
                                           const slam::MapEvalConfig& config, const cv::Size& camera_view) {
  slam::GroundTruthMap gt(config);
  for (size_t i = 0; i < fused.scans.size(); ++i)
    gt.addScan(camera_view.empty() ? fused.scans[i] : inCameraView(fused.scans[i], calib, camera_view), fused.poses[i]);
  return gt;
}

}  // namespace

std::vector<size_t> fusedFrames(const std::string& map_dir, const PipelineRunOutput& run) {
  std::vector<size_t> frames = slam::MapLayout::scanFrames(map_dir + "/pcd");  // sorted
  if (frames.empty()) {
    for (const auto& k : run.report.at("per_keyframe")) frames.push_back(k.at("frame").get<size_t>());
    std::sort(frames.begin(), frames.end());
  }
  return frames;
}

FusedScans loadFusedScans(const KittiSequence& seq, const PipelineRunOutput& run, const std::vector<size_t>& frames) {
  FusedScans f;
  FrameContent what;
  what.labels = true;
  for (const size_t frame : frames) {
    if (frame < run.first_frame || frame - run.first_frame >= run.poses_velo.size()) continue;
    f.scans.push_back(seq.load(frame, what).scan);
    f.poses.push_back(run.poses_velo[frame - run.first_frame]);
  }
  return f;
}

std::optional<MapScore> scoreMapFile(const std::string& path, const FusedScans& fused, const KittiCalibration& calib,
                                     const CompareOptions& o, const cv::Size& camera_view, MapRule rule) {
  if (!std::filesystem::is_regular_file(path)) return std::nullopt;
  auto [cloud, voxel] = readMap(path);
  slam::MapEvalConfig config;
  config.tolerance = o.map_tolerance;
  config.max_range = o.map_max_range;
  config.voxel = rule == MapRule::kOwnVoxel ? voxel : 0.0;
  const slam::GroundTruthMap gt = groundTruthAtEstimate(fused, calib, config, camera_view);
  MapScore m;
  m.file = path;
  m.voxel = voxel;
  m.scores = slam::scoreMap(cloud, gt, config);
  return m;
}


}  // namespace riw::app
