#pragma once
// Point-cloud files written and read without PCL io: PCD v0.7 (PCL's format, binary or ascii,
// with the VIEWPOINT header line tx ty tz qw qx qy qz) and PLY (binary little endian or ascii).
// Writers are atomic (riw::writeBytesAtomic); readers throw riw::Error naming the file and,
// in the header, the line.
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>

#include <string>
#include <vector>

namespace riw::slam {

struct PcdWriteOptions {
  SE3 viewpoint;                       // VIEWPOINT: the sensor pose (identity by default)
  bool intensity = true;               // FIELDS x y z intensity (else x y z)
  std::vector<std::string> comments;   // extra "# ..." header lines (after the first one)
};

/// Binary PCD: FIELDS x y z [intensity], SIZE 4, TYPE F, WIDTH = POINTS, HEIGHT 1.
void writePcd(const std::string& path, const PointCloud& cloud, const PcdWriteOptions& options = {});

struct PcdFile {
  PointCloud cloud;                   // x y z (+ intensity when the file has it, else 0)
  bool has_intensity = false;
  SE3 viewpoint;                      // identity when the header has none
  std::vector<std::string> fields;    // as in FIELDS
  std::vector<std::string> comments;  // header comment lines without the leading '#'
  size_t non_finite_dropped = 0;      // points with NaN/inf coordinates (PCL's invalid points)
};

/// Reads DATA ascii and binary PCD files with any F/U/I field types (binary_compressed is
/// refused). Points with non-finite coordinates are dropped and counted.
PcdFile readPcd(const std::string& path);

/// Binary little-endian PLY with float x y z intensity.
void writePly(const std::string& path, const PointCloud& cloud);
/// Reads the vertex element of an ascii or binary little-endian PLY (x y z, optional
/// intensity; scalar properties of any type; the vertex element must come first).
PointCloud readPly(const std::string& path);

/// readPcd or readPly by the file's extension (.pcd / .ply).
PointCloud readPointFile(const std::string& path);

}  // namespace riw::slam
