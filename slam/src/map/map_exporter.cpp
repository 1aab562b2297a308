#include <riw/core/atomic_file.hpp>
#include <riw/core/config.hpp>
#include <riw/slam/map/map_exporter.hpp>
#include <riw/slam/map/map_fusion.hpp>
#include <riw/slam/map/point_file_io.hpp>
#include <riw/slam/map/transform_cloud.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>

namespace riw::slam {

void MapExportConfig::read(ConfigReader& section) {
  section.get("ply", ply).get("accumulated", accumulated).get("octomap", octomap).get("full_resolution", full_resolution);
  ConfigReader v = section.section("top_view");
  view.read(v);
}

std::string MapLayout::benchmarkScan(const std::string& dir, size_t frame) {
  char name[32];
  std::snprintf(name, sizeof(name), "%06zu.pcd", frame);
  return dir + "/pcd/" + name;
}

SE3 kittiVelodyneWorldPose(const SE3& T_world_cam0, const SE3& T_cam0_velo) {
  return T_cam0_velo.inverse() * T_world_cam0 * T_cam0_velo;
}

std::vector<size_t> MapLayout::scanFrames(const std::string& pcd_dir) {
  std::vector<size_t> frames;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(pcd_dir, ec)) {
    const std::string stem = entry.path().stem().string();
    if (entry.path().extension() != ".pcd" || stem.empty() || stem.find_first_not_of("0123456789") != std::string::npos)
      continue;
    frames.push_back(std::stoul(stem));
  }
  std::sort(frames.begin(), frames.end());
  return frames;
}

MapExporter::MapExporter(std::string dir, const MapExportConfig& config) : dir_(std::move(dir)), config_(config) {
  ensureDirectory(dir_);
  for (const size_t frame : MapLayout::scanFrames(dir_ + "/pcd")) {
    std::error_code ec;
    std::filesystem::remove(MapLayout::benchmarkScan(dir_, frame), ec);
  }
}

std::string MapExporter::writeKeyframeScan(size_t frame, const PointCloud& scan_sensor, const SE3& T_world_sensor) const {
  const PointCloud world = transformCloud(scan_sensor, T_world_sensor);
  PcdWriteOptions options;
  options.viewpoint = T_world_sensor;
  const std::string path = MapLayout::benchmarkScan(dir_, frame);
  writePcd(path, world, options);
  return path;
}

MapExportSummary MapExporter::writeMaps(const MapFusion& fusion, const PointCloud& removed_world) const {
  MapExportSummary summary;
  std::ostringstream voxel;
  voxel << "riwslam voxel_size " << fusion.config().map_voxel;
  PcdWriteOptions map_options;
  map_options.comments = {voxel.str()};
  MapCleaning cleaning = fusion.clean();
  const PointCloud& cleaned = cleaning.cleaned;
  // The points the visibility check removed join the dynamic filter's removed points.
  PointCloud removed = removed_world;
  for (size_t i = 0; i < cleaning.visibility_removed.size(); ++i) removed.push(cleaning.visibility_removed, i);
  summary.cleaned_points = cleaned.size();
  summary.removed_points = removed.size();
  summary.visibility_removed_points = cleaning.visibility_removed.size();
  writePcd(MapLayout::cleanedPcd(dir_), cleaned, map_options);
  if (config_.ply) writePly(MapLayout::cleanedPly(dir_), cleaned);
  std::error_code ec;  // a full map of an earlier run would not match this one's
  std::filesystem::remove(MapLayout::cleanedFullPcd(dir_), ec);
  if (config_.full_resolution && fusion.config().full_resolution) {
    summary.cleaned_full_points = cleaning.cleaned_full.size();
    writePcd(MapLayout::cleanedFullPcd(dir_), cleaning.cleaned_full);
  }
  if (config_.accumulated) {
    const PointCloud all = fusion.accumulatedMap();
    summary.accumulated_points = all.size();
    writePcd(MapLayout::accumulatedPcd(dir_), all, map_options);
  }
  writePcd(MapLayout::removedPcd(dir_), removed);
  if (config_.octomap) fusion.writeOctree(MapLayout::octomap(dir_));
  if (config_.top_view) writeImageAtomic(MapLayout::topView(dir_), renderTopView(cleaned, removed, config_.view));
  return summary;
}

}  // namespace riw::slam
