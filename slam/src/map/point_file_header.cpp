#include "point_file_header.hpp"

#include <riw/core/error.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>

namespace riw::slam::detail {
namespace {

std::vector<std::string> splitWords(const std::string& s) {
  std::istringstream is(s);
  std::vector<std::string> out;
  for (std::string w; is >> w;) out.push_back(w);
  return out;
}

bool parseDouble(const std::string& s, double& v) {
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0';
}

bool parseSize(const std::string& s, size_t& v) {
  // At most 19 digits: no overflow (stoull would throw out_of_range past 2^64).
  if (s.empty() || s.size() > 19 || s.find_first_not_of("0123456789") != std::string::npos) return false;
  v = std::stoull(s);
  return true;
}

bool supportedScalar(char type, int size) {
  if (type == 'F') return size == 4 || size == 8;
  return (type == 'U' || type == 'I') && (size == 1 || size == 2 || size == 4 || size == 8);
}

/// Line-by-line reading of a header or an ascii body, counting lines for error messages.
struct LineReader {
  const std::string& data;
  size_t pos = 0;
  long lineno = 0;
  bool done() const { return pos >= data.size(); }
  std::string next() {
    size_t eol = data.find('\n', pos);
    if (eol == std::string::npos) eol = data.size();
    std::string line = data.substr(pos, eol - pos);
    pos = eol + 1;
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return line;
  }
};

/// Checks that the ascii rows from `r` hold `rows` records of `columns` numbers (blank lines
/// skipped); `number_columns` are the ones that must parse as numbers (nan allowed).
void validateAsciiRows(const std::string& path, LineReader r, size_t rows, size_t columns,
                       const std::vector<size_t>& number_columns, const char* what) {
  for (size_t read = 0; read < rows;) {
    if (r.done())
      throwFileError(path, r.lineno, "ascii data ends after " + std::to_string(read) + " of " + std::to_string(rows) + " " + what);
    const std::vector<std::string> w = splitWords(r.next());
    if (w.empty()) continue;
    if (w.size() != columns)
      throwFileError(path, r.lineno, "expected " + std::to_string(columns) + " values, found " + std::to_string(w.size()));
    for (size_t c : number_columns) {
      double v = 0;
      const std::string& s = w[c];
      if (!parseDouble(s, v) && s != "nan" && s != "NaN") throwFileError(path, r.lineno, "bad number '" + s + "'");
    }
    ++read;
  }
}

/// Columns of x, y, z (and intensity) in an ascii row; throws when x, y or z is missing.
std::vector<size_t> coordinateColumns(const std::string& path, const std::vector<ScalarField>& fields,
                                      bool& has_intensity, const char* where) {
  std::vector<size_t> out;
  size_t column = 0;
  int found = 0;
  has_intensity = false;
  for (const ScalarField& f : fields) {
    if (f.name == "x" || f.name == "y" || f.name == "z") ++found, out.push_back(column);
    if (f.name == "intensity") has_intensity = true, out.push_back(column);
    column += f.count;
  }
  if (found < 3) throwFileError(path, 0, std::string(where) + " lacks x, y or z");
  return out;
}

}  // namespace

std::string readWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throwFileError(path, 0, "cannot open file");
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

PcdHeader parsePcdHeader(const std::string& path, const std::string& data) {
  PcdHeader h;
  std::vector<std::string> names;
  std::vector<int> sizes, counts;
  std::vector<char> types;
  size_t width = 0, height = 1;
  bool have_points = false, have_width = false;
  LineReader r{data};
  while (h.encoding.empty()) {
    if (r.done()) throwFileError(path, r.lineno, "header ends before a DATA line");
    const std::string line = r.next();
    if (line.empty()) continue;
    if (line[0] == '#') {
      const size_t start = line.find_first_not_of(" ", 1);
      h.comments.push_back(start == std::string::npos ? "" : line.substr(start));
      continue;
    }
    const std::vector<std::string> w = splitWords(line);
    if (w.empty()) continue;  // blanks only
    const std::string& key = w[0];
    const std::vector<std::string> values(w.begin() + 1, w.end());
    const long lineno = r.lineno;
    auto ints = [&](std::vector<int>& out) {
      out.clear();
      for (const std::string& s : values) {
        size_t v = 0;
        if (!parseSize(s, v) || v == 0 || v > (1u << 20))
          throwFileError(path, lineno, key + " expects integers in [1, 1048576], found '" + s + "'");
        out.push_back(static_cast<int>(v));
      }
    };
    auto one = [&](size_t& out) {
      if (values.size() != 1 || !parseSize(values[0], out)) throwFileError(path, lineno, key + " expects one integer");
    };
    if (key == "VERSION") {
    } else if (key == "FIELDS") {
      names = values;
    } else if (key == "SIZE") {
      ints(sizes);
    } else if (key == "TYPE") {
      types.clear();
      for (const std::string& s : values) {
        if (s.size() != 1 || (s[0] != 'F' && s[0] != 'U' && s[0] != 'I'))
          throwFileError(path, lineno, "TYPE must be F, U or I, found '" + s + "'");
        types.push_back(s[0]);
      }
    } else if (key == "COUNT") {
      ints(counts);
    } else if (key == "WIDTH") {
      one(width);
      have_width = true;
    } else if (key == "HEIGHT") {
      one(height);
    } else if (key == "POINTS") {
      one(h.points);
      have_points = true;
    } else if (key == "VIEWPOINT") {
      double v[7];
      if (values.size() != 7) throwFileError(path, lineno, "VIEWPOINT expects 7 numbers (tx ty tz qw qx qy qz)");
      for (int k = 0; k < 7; ++k)
        if (!parseDouble(values[k], v[k]) || !std::isfinite(v[k]))
          throwFileError(path, lineno, "VIEWPOINT has a bad number '" + values[k] + "'");
      const Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
      if (q.norm() < 1e-9) throwFileError(path, lineno, "VIEWPOINT quaternion is zero");
      h.viewpoint = SE3(q, Eigen::Vector3d(v[0], v[1], v[2]));
    } else if (key == "DATA") {
      if (values.size() != 1) throwFileError(path, lineno, "DATA expects ascii, binary or binary_compressed");
      h.encoding = values[0];
      if (h.encoding != "ascii" && h.encoding != "binary" && h.encoding != "binary_compressed")
        throwFileError(path, lineno, "unknown DATA '" + h.encoding + "'");
      h.data_line = lineno;
    } else {
      throwFileError(path, lineno, "unknown header key '" + key + "'");
    }
  }
  h.data_offset = std::min(r.pos, data.size());
  const size_t nf = names.size();
  if (nf == 0) throwFileError(path, 0, "header has no FIELDS line");
  if (counts.empty()) counts.assign(nf, 1);
  if (sizes.size() != nf || types.size() != nf || counts.size() != nf)
    throwFileError(path, 0, "FIELDS, SIZE, TYPE and COUNT have different lengths");
  if (have_width && height != 0 && width > std::numeric_limits<size_t>::max() / height)
    throwFileError(path, 0, "WIDTH x HEIGHT overflows");
  if (!have_points) {
    if (!have_width) throwFileError(path, 0, "header has neither POINTS nor WIDTH");
    h.points = width * height;
  } else if (have_width && width * height != h.points) {
    // PCL sizes its buffers by WIDTH x HEIGHT: the two must agree.
    throwFileError(path, 0, "POINTS " + std::to_string(h.points) + " differs from WIDTH x HEIGHT " +
                                std::to_string(width * height));
  }
  h.width = have_width ? width : h.points;
  h.height = have_width ? height : 1;
  for (size_t f = 0; f < nf; ++f) {
    if (!supportedScalar(types[f], sizes[f]))
      throwFileError(path, 0, "field '" + names[f] + "' has an unsupported TYPE/SIZE");
    h.fields.push_back({names[f], types[f], sizes[f], counts[f]});
    h.stride += static_cast<size_t>(sizes[f]) * counts[f];
    h.columns += counts[f];
  }
  coordinateColumns(path, h.fields, h.has_intensity, "FIELDS");
  return h;
}

namespace {
void validateData(const std::string& path, const std::string& data, const PcdHeader& h) {
  const size_t available = data.size() - h.data_offset;
  if (h.encoding == "binary") {
    if (available / h.stride < h.points)
      throwFileError(path, 0, "binary data is truncated: " + std::to_string(h.points) + " points of " +
                                  std::to_string(h.stride) + " bytes announced, found " + std::to_string(available) + " bytes");
  } else if (h.encoding == "binary_compressed") {
    if (h.points == 0 && available == 0) return;
    uint32_t sizes[2] = {0, 0};  // compressed, uncompressed (PCL's layout)
    if (available < sizeof sizes) throwFileError(path, h.data_line + 1, "binary_compressed data has no size words");
    std::memcpy(sizes, data.data() + h.data_offset, sizeof sizes);
    if (h.points > std::numeric_limits<uint32_t>::max() / h.stride || sizes[1] != h.points * h.stride)
      throwFileError(path, h.data_line + 1, "binary_compressed: uncompressed size " + std::to_string(sizes[1]) + " is not " +
                                                std::to_string(h.points) + " points of " + std::to_string(h.stride) + " bytes");
    if (sizes[0] > available - sizeof sizes)
      throwFileError(path, h.data_line + 1, "binary_compressed data is truncated: " + std::to_string(sizes[0]) +
                                                " compressed bytes announced, found " + std::to_string(available - sizeof sizes));
    // LZF expands at most ~88x (a 3-byte back reference yields 264 bytes): more is corruption,
    // and must not become an allocation.
    if (static_cast<uint64_t>(sizes[1]) > 100ull * sizes[0] + 64)
      throwFileError(path, h.data_line + 1, "binary_compressed sizes are inconsistent (" + std::to_string(sizes[0]) +
                                                " bytes cannot expand to " + std::to_string(sizes[1]) + ")");
  } else {
    bool intensity = false;
    const std::vector<size_t> numbers = coordinateColumns(path, h.fields, intensity, "FIELDS");
    LineReader r{data, h.data_offset, h.data_line};
    validateAsciiRows(path, r, h.points, h.columns, numbers, "points");
  }
}
}  // namespace

void validatePcdData(const std::string& path, const std::string& data, const PcdHeader& h) {
  validateData(path, data, h);
  // PCL keeps WIDTH and HEIGHT as 32-bit numbers (checked after the data: a bogus count is
  // reported as the truncation it is).
  if (h.width > std::numeric_limits<uint32_t>::max() || h.height > std::numeric_limits<uint32_t>::max())
    throwFileError(path, 0, "WIDTH or HEIGHT beyond 2^32");
}

namespace {
// PLY scalar type names -> (type letter, size).
bool plyType(const std::string& name, char& type, int& size) {
  struct Entry { const char* a; const char* b; char t; int s; };
  static const Entry table[] = {{"char", "int8", 'I', 1},     {"uchar", "uint8", 'U', 1}, {"short", "int16", 'I', 2},
                                {"ushort", "uint16", 'U', 2}, {"int", "int32", 'I', 4},   {"uint", "uint32", 'U', 4},
                                {"float", "float32", 'F', 4}, {"double", "float64", 'F', 8}};
  for (const Entry& e : table)
    if (name == e.a || name == e.b) {
      type = e.t;
      size = e.s;
      return true;
    }
  return false;
}
}  // namespace

PlyHeader parsePlyHeader(const std::string& path, const std::string& data) {
  PlyHeader h;
  LineReader r{data};
  auto nextLine = [&]() {
    if (r.done()) throwFileError(path, r.lineno, "header ends before end_header");
    return r.next();
  };
  if (nextLine() != "ply") throwFileError(path, 1, "not a PLY file (first line is not 'ply')");
  bool in_vertex = false, vertex_done = false;
  for (;;) {
    const std::string line = nextLine();
    const std::vector<std::string> w = splitWords(line);
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header") break;
    if (w[0] == "format") {
      if (w.size() != 3) throwFileError(path, r.lineno, "bad format line");
      if (w[1] != "binary_little_endian" && w[1] != "binary_big_endian" && w[1] != "ascii")
        throwFileError(path, r.lineno, "unsupported PLY format '" + w[1] + "'");
      h.format = w[1];
    } else if (w[0] == "element") {
      if (w.size() != 3) throwFileError(path, r.lineno, "bad element line");
      if (in_vertex) vertex_done = true;
      in_vertex = false;
      if (w[1] == "vertex") {
        if (!h.properties.empty() || vertex_done) throwFileError(path, r.lineno, "duplicate vertex element");
        if (!parseSize(w[2], h.vertices)) throwFileError(path, r.lineno, "bad vertex count '" + w[2] + "'");
        in_vertex = true;
      } else if (!vertex_done) {
        throwFileError(path, r.lineno, "the vertex element must come first");
      } else {
        size_t n = 0;
        if (!parseSize(w[2], n)) throwFileError(path, r.lineno, "bad element count '" + w[2] + "'");
      }
    } else if (w[0] == "property") {
      if (!in_vertex) continue;
      ScalarField f;
      if (w.size() != 3 || !plyType(w[1], f.type, f.size))
        throwFileError(path, r.lineno, "unsupported vertex property '" + line + "'");
      f.name = w[2];
      h.properties.push_back(f);
      h.stride += f.size;
    } else {
      throwFileError(path, r.lineno, "unknown header line '" + line + "'");
    }
  }
  if (h.format.empty()) throwFileError(path, 0, "header has no format line");
  h.data_offset = std::min(r.pos, data.size());
  h.data_line = r.lineno;
  bool intensity = false;
  coordinateColumns(path, h.properties, intensity, "vertex element");
  return h;
}

void validatePlyData(const std::string& path, const std::string& data, const PlyHeader& h) {
  const size_t available = data.size() - h.data_offset;
  if (h.format != "ascii") {
    if (available / h.stride < h.vertices)
      throwFileError(path, 0, "binary data is truncated: " + std::to_string(h.vertices) + " vertices of " +
                                  std::to_string(h.stride) + " bytes announced, found " + std::to_string(available) + " bytes");
    return;
  }
  bool intensity = false;
  const std::vector<size_t> numbers = coordinateColumns(path, h.properties, intensity, "vertex element");
  validateAsciiRows(path, LineReader{data, h.data_offset, h.data_line}, h.vertices, h.properties.size(), numbers,
                    "vertices");
}

}  // namespace riw::slam::detail
