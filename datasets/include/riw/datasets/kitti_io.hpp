#pragma once
// KITTI odometry / SemanticKITTI file formats. Readers throw riw::Error naming the file and,
// for text files, the line ("poses.txt:3: expected 12 numbers, found 11"). Writers are atomic.
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>

#include <string>
#include <vector>

namespace riw::kitti {

/// poses/XX.txt: one row-major 3x4 [R|t] per line (T_world_cam0), 12 finite numbers.
std::vector<SE3> readPoses(const std::string& path);
/// Written in the devkit's %e style with 12 decimals (%.12e), so a write/read round trip keeps
/// poses to ~1e-12 relative.
void writePoses(const std::string& path, const std::vector<SE3>& poses);
/// times.txt: one timestamp (seconds) per line.
std::vector<double> readTimes(const std::string& path);
void writeTimes(const std::string& path, const std::vector<double>& times);

/// velodyne/NNNNNN.bin: float32 x, y, z, reflectance. Size must be a multiple of 16 bytes and
/// every value finite (a NaN point is an error naming the file and the point index).
PointCloud readVelodyne(const std::string& path);
void writeVelodyne(const std::string& path, const PointCloud& cloud);
/// labels/NNNNNN.label: uint32 per point; expected_points > 0 checks the count.
std::vector<uint32_t> readLabels(const std::string& path, size_t expected_points = 0);
void writeLabels(const std::string& path, const std::vector<uint32_t>& labels);

/// "000042"
std::string frameName(size_t index);

}  // namespace riw::kitti
