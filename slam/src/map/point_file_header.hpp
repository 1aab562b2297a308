#pragma once
// Header parsing and data validation of PCD and PLY files, before PCL decodes them: every size a
// file announces is checked against the bytes it holds (nothing is allocated from an unchecked
// count), and every error names the file and, where there is one, the line.
#include <riw/core/se3.hpp>

#include <string>
#include <vector>

namespace riw::slam::detail {

struct ScalarField {
  std::string name;
  char type = 'F';  // F (float), U (unsigned), I (signed)
  int size = 4;     // bytes
  int count = 1;
};

struct PcdHeader {
  std::vector<ScalarField> fields;
  size_t points = 0;
  size_t width = 0, height = 1;  // WIDTH x HEIGHT = points (WIDTH = points when absent)
  std::string encoding;  // ascii | binary | binary_compressed
  size_t data_offset = 0;
  long data_line = 0;    // the DATA line's number
  SE3 viewpoint;
  std::vector<std::string> comments;
  size_t stride = 0;     // bytes per point
  size_t columns = 0;    // values per ascii row
  bool has_intensity = false;
};

/// Parses the header; throws riw::Error "path:line: ..." on anything PCL's format does not allow.
PcdHeader parsePcdHeader(const std::string& path, const std::string& data);
/// Checks the data section against the header: binary length, binary_compressed sizes (within
/// the file, the uncompressed size matching the points), ascii rows of the announced width with
/// numbers where x, y, z and intensity are.
void validatePcdData(const std::string& path, const std::string& data, const PcdHeader& header);

struct PlyHeader {
  std::string format;  // ascii | binary_little_endian | binary_big_endian
  size_t vertices = 0;
  std::vector<ScalarField> properties;  // of the vertex element
  size_t data_offset = 0;
  long data_line = 0;  // the end_header line's number
  size_t stride = 0;
};

PlyHeader parsePlyHeader(const std::string& path, const std::string& data);
void validatePlyData(const std::string& path, const std::string& data, const PlyHeader& header);

/// The whole file (throws "path: cannot open file").
std::string readWholeFile(const std::string& path);

}  // namespace riw::slam::detail
