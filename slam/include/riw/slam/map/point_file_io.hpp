#pragma once
// Point-cloud files through PCL's I/O: PCD v0.7 (ascii, binary, binary_compressed, with the
// VIEWPOINT header line tx ty tz qw qx qy qz) and PLY (ascii, binary either endianness). Headers
// are validated before PCL decodes the data, so a malformed file is a riw::Error naming the file
// and, where there is one, the line, never a crash or an allocation from an unchecked size.
// Writers are atomic (riw::writeBytesAtomic).
#include <riw/core/point_cloud.hpp>
#include <riw/core/se3.hpp>

#include <string>
#include <vector>

namespace riw::slam {

enum class PcdEncoding { kBinary, kAscii, kBinaryCompressed };
/// "binary" | "ascii" | "binary_compressed" (throws riw::Error otherwise).
PcdEncoding parsePcdEncoding(const std::string& name);

struct PcdWriteOptions {
  PcdEncoding encoding = PcdEncoding::kBinary;
  SE3 viewpoint;                       // VIEWPOINT: the sensor pose (identity by default)
  bool intensity = true;               // FIELDS x y z intensity (else x y z)
  std::vector<std::string> comments;   // extra "# ..." header lines (after the first one)
};

/// FIELDS x y z [intensity], SIZE 4, TYPE F, WIDTH = POINTS, HEIGHT 1; the comments follow
/// PCL's first header line.
void writePcd(const std::string& path, const PointCloud& cloud, const PcdWriteOptions& options = {});

struct PcdFile {
  PointCloud cloud;                   // x y z (+ intensity when the file has it, else 0)
  bool has_intensity = false;
  SE3 viewpoint;                      // identity when the header has none
  std::vector<std::string> fields;    // as in FIELDS
  std::vector<std::string> comments;  // header comment lines without the leading '#'
  size_t non_finite_dropped = 0;      // points with NaN/inf coordinates (PCL's invalid points)
  std::string encoding;               // DATA: ascii | binary | binary_compressed
};

/// Reads PCD files of any DATA encoding and F/U/I field types. Points with non-finite
/// coordinates are dropped and counted.
PcdFile readPcd(const std::string& path);

/// Binary little-endian PLY with float x y z intensity (PCL's PLYWriter).
void writePly(const std::string& path, const PointCloud& cloud);
/// Reads the vertex element of an ascii or binary PLY (x y z, optional intensity, also as
/// CloudCompare's scalar_Intensity; scalar properties of any type; the vertex element first).
PointCloud readPly(const std::string& path);

/// readPcd or readPly by the file's extension (.pcd / .ply).
PointCloud readPointFile(const std::string& path);

}  // namespace riw::slam
