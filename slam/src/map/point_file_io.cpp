#include <riw/core/atomic_file.hpp>
#include <riw/core/error.hpp>
#include <riw/slam/map/point_file_io.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>

namespace riw::slam {

namespace {

std::string readWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throwFileError(path, 0, "cannot open file");
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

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

/// How many records of `stride` bytes the `available` bytes hold, without overflow.
size_t recordsIn(size_t available, size_t stride) { return stride == 0 ? 0 : available / stride; }

/// A reserve bound for n points that the file's bytes can actually hold (each point takes at
/// least `min_bytes`), so a bogus count fails as "truncated" instead of allocating.
size_t plausiblePoints(size_t n, size_t file_bytes, size_t min_bytes) {
  return std::min(n, file_bytes / std::max<size_t>(1, min_bytes) + 1);
}

// Reads one little-endian scalar of PCD type (F/U/I) and byte size.
bool scalarFromBytes(const char* p, char type, int size, double& out) {
  switch (type) {
    case 'F':
      if (size == 4) { float f; std::memcpy(&f, p, 4); out = f; return true; }
      if (size == 8) { double d; std::memcpy(&d, p, 8); out = d; return true; }
      return false;
    case 'U':
      if (size == 1) { uint8_t v; std::memcpy(&v, p, 1); out = v; return true; }
      if (size == 2) { uint16_t v; std::memcpy(&v, p, 2); out = v; return true; }
      if (size == 4) { uint32_t v; std::memcpy(&v, p, 4); out = v; return true; }
      if (size == 8) { uint64_t v; std::memcpy(&v, p, 8); out = static_cast<double>(v); return true; }
      return false;
    case 'I':
      if (size == 1) { int8_t v; std::memcpy(&v, p, 1); out = v; return true; }
      if (size == 2) { int16_t v; std::memcpy(&v, p, 2); out = v; return true; }
      if (size == 4) { int32_t v; std::memcpy(&v, p, 4); out = v; return true; }
      if (size == 8) { int64_t v; std::memcpy(&v, p, 8); out = static_cast<double>(v); return true; }
      return false;
    default:
      return false;
  }
}

std::string formatFloat(double v) {
  std::ostringstream os;
  os.precision(9);
  os << v;
  return os.str();
}

// Pushes a point, dropping non-finite coordinates.
void addPoint(PointCloud& cloud, size_t& dropped, double x, double y, double z, double intensity) {
  const Eigen::Vector3f p(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
  if (!p.allFinite()) {
    ++dropped;
    return;
  }
  cloud.push(p, static_cast<float>(intensity));
}

}  // namespace

void writePcd(const std::string& path, const PointCloud& cloud, const PcdWriteOptions& options) {
  for (const std::string& c : options.comments)
    if (c.find('\n') != std::string::npos) throw Error("writePcd: comment lines must not contain newlines");
  std::ostringstream h;
  h << "# .PCD v0.7 - Point Cloud Data file format\n";
  for (const std::string& c : options.comments) h << "# " << c << "\n";
  const Eigen::Quaterniond& q = options.viewpoint.quaternion();
  const Eigen::Vector3d& t = options.viewpoint.translation();
  h << "VERSION 0.7\n"
    << (options.intensity ? "FIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
                          : "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n")
    << "WIDTH " << cloud.size() << "\nHEIGHT 1\n"
    << "VIEWPOINT " << formatFloat(t.x()) << " " << formatFloat(t.y()) << " " << formatFloat(t.z()) << " "
    << formatFloat(q.w()) << " " << formatFloat(q.x()) << " " << formatFloat(q.y()) << " " << formatFloat(q.z()) << "\n"
    << "POINTS " << cloud.size() << "\nDATA binary\n";
  const std::string header = h.str();
  const size_t stride = options.intensity ? 16 : 12;
  std::string bytes(header.size() + stride * cloud.size(), '\0');
  std::memcpy(bytes.data(), header.data(), header.size());
  char* out = bytes.data() + header.size();
  for (size_t i = 0; i < cloud.size(); ++i, out += stride) {
    std::memcpy(out, cloud.xyz[i].data(), 12);
    if (options.intensity) {
      const float v = i < cloud.intensity.size() ? cloud.intensity[i] : 0.f;
      std::memcpy(out + 12, &v, 4);
    }
  }
  writeBytesAtomic(path, bytes.data(), bytes.size());
}

PcdFile readPcd(const std::string& path) {
  const std::string data = readWholeFile(path);
  PcdFile file;
  std::vector<int> sizes, counts;
  std::vector<char> types;
  size_t width = 0, height = 1, points = 0;
  bool have_points = false, have_width = false;
  std::string encoding;
  size_t pos = 0;
  long lineno = 0;
  while (encoding.empty()) {
    if (pos >= data.size()) throwFileError(path, lineno, "header ends before a DATA line");
    size_t eol = data.find('\n', pos);
    if (eol == std::string::npos) eol = data.size();
    std::string line = data.substr(pos, eol - pos);
    pos = eol + 1;
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (line[0] == '#') {
      const size_t start = line.find_first_not_of(" ", 1);
      file.comments.push_back(start == std::string::npos ? "" : line.substr(start));
      continue;
    }
    const std::vector<std::string> w = splitWords(line);
    if (w.empty()) continue;  // blanks only
    const std::string& key = w[0];
    const std::vector<std::string> values(w.begin() + 1, w.end());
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
      file.fields = values;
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
      one(points);
      have_points = true;
    } else if (key == "VIEWPOINT") {
      double v[7];
      if (values.size() != 7) throwFileError(path, lineno, "VIEWPOINT expects 7 numbers (tx ty tz qw qx qy qz)");
      for (int k = 0; k < 7; ++k)
        if (!parseDouble(values[k], v[k]) || !std::isfinite(v[k]))
          throwFileError(path, lineno, "VIEWPOINT has a bad number '" + values[k] + "'");
      const Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
      if (q.norm() < 1e-9) throwFileError(path, lineno, "VIEWPOINT quaternion is zero");
      file.viewpoint = SE3(q, Eigen::Vector3d(v[0], v[1], v[2]));
    } else if (key == "DATA") {
      if (values.size() != 1) throwFileError(path, lineno, "DATA expects ascii, binary or binary_compressed");
      encoding = values[0];
      if (encoding == "binary_compressed") throwFileError(path, lineno, "DATA binary_compressed is not supported");
      if (encoding != "ascii" && encoding != "binary") throwFileError(path, lineno, "unknown DATA '" + encoding + "'");
    } else {
      throwFileError(path, lineno, "unknown header key '" + key + "'");
    }
  }
  const size_t nf = file.fields.size();
  if (nf == 0) throwFileError(path, 0, "header has no FIELDS line");
  if (counts.empty()) counts.assign(nf, 1);
  if (sizes.size() != nf || types.size() != nf || counts.size() != nf)
    throwFileError(path, 0, "FIELDS, SIZE, TYPE and COUNT have different lengths");
  if (!have_points) {
    if (!have_width) throwFileError(path, 0, "header has neither POINTS nor WIDTH");
    if (height != 0 && width > std::numeric_limits<size_t>::max() / height)
      throwFileError(path, 0, "WIDTH x HEIGHT overflows");
    points = width * height;
  }
  int ix = -1, iy = -1, iz = -1, ii = -1;
  std::vector<size_t> offset(nf), column(nf);
  size_t stride = 0, columns = 0;
  for (size_t f = 0; f < nf; ++f) {
    double probe = 0;
    char zeros[8] = {};
    if (!scalarFromBytes(zeros, types[f], sizes[f], probe))
      throwFileError(path, 0, "field '" + file.fields[f] + "' has an unsupported TYPE/SIZE");
    offset[f] = stride;
    column[f] = columns;
    stride += static_cast<size_t>(sizes[f]) * counts[f];
    columns += counts[f];
    const std::string& name = file.fields[f];
    int* slot = name == "x" ? &ix : name == "y" ? &iy : name == "z" ? &iz : name == "intensity" ? &ii : nullptr;
    if (slot) *slot = static_cast<int>(f);
  }
  if (ix < 0 || iy < 0 || iz < 0) throwFileError(path, 0, "FIELDS lacks x, y or z");
  file.has_intensity = ii >= 0;
  const size_t available = data.size() - std::min(pos, data.size());
  if (encoding == "binary") {
    if (recordsIn(available, stride) < points)
      throwFileError(path, 0, "binary data is truncated: " + std::to_string(points) + " points of " + std::to_string(stride) +
                                  " bytes announced, found " + std::to_string(available) + " bytes");
    file.cloud.reserve(points);
    const char* base = data.data() + pos;
    for (size_t i = 0; i < points; ++i) {
      const char* row = base + i * stride;
      double x = 0, y = 0, z = 0, in = 0;
      scalarFromBytes(row + offset[ix], types[ix], sizes[ix], x);
      scalarFromBytes(row + offset[iy], types[iy], sizes[iy], y);
      scalarFromBytes(row + offset[iz], types[iz], sizes[iz], z);
      if (ii >= 0) scalarFromBytes(row + offset[ii], types[ii], sizes[ii], in);
      addPoint(file.cloud, file.non_finite_dropped, x, y, z, in);
    }
  } else {
    file.cloud.reserve(plausiblePoints(points, available, 2 * columns));  // "0 " per value at least
    size_t read = 0;
    while (read < points) {
      if (pos >= data.size())
        throwFileError(path, lineno, "ascii data ends after " + std::to_string(read) + " of " + std::to_string(points) + " points");
      size_t eol = data.find('\n', pos);
      if (eol == std::string::npos) eol = data.size();
      const std::string line = data.substr(pos, eol - pos);
      pos = eol + 1;
      ++lineno;
      const std::vector<std::string> w = splitWords(line);
      if (w.empty()) continue;
      if (w.size() != columns)
        throwFileError(path, lineno, "expected " + std::to_string(columns) + " values, found " + std::to_string(w.size()));
      double v[4] = {0, 0, 0, 0};
      const int want[4] = {ix, iy, iz, ii};
      for (int k = 0; k < 4; ++k) {
        if (want[k] < 0) continue;
        const std::string& s = w[column[want[k]]];
        if (!parseDouble(s, v[k]) && s != "nan" && s != "NaN") throwFileError(path, lineno, "bad number '" + s + "'");
        if (s == "nan" || s == "NaN") v[k] = std::nan("");
      }
      addPoint(file.cloud, file.non_finite_dropped, v[0], v[1], v[2], v[3]);
      ++read;
    }
  }
  return file;
}

void writePly(const std::string& path, const PointCloud& cloud) {
  std::ostringstream h;
  h << "ply\nformat binary_little_endian 1.0\ncomment riwslam point map\nelement vertex " << cloud.size()
    << "\nproperty float x\nproperty float y\nproperty float z\nproperty float intensity\nend_header\n";
  const std::string header = h.str();
  std::string bytes(header.size() + 16 * cloud.size(), '\0');
  std::memcpy(bytes.data(), header.data(), header.size());
  char* out = bytes.data() + header.size();
  for (size_t i = 0; i < cloud.size(); ++i, out += 16) {
    std::memcpy(out, cloud.xyz[i].data(), 12);
    const float v = i < cloud.intensity.size() ? cloud.intensity[i] : 0.f;
    std::memcpy(out + 12, &v, 4);
  }
  writeBytesAtomic(path, bytes.data(), bytes.size());
}

namespace {
// PLY scalar type names -> (PCD-style type letter, size).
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

PointCloud readPly(const std::string& path) {
  const std::string data = readWholeFile(path);
  size_t pos = 0;
  long lineno = 0;
  auto nextLine = [&]() {
    if (pos >= data.size()) throwFileError(path, lineno, "header ends before end_header");
    size_t eol = data.find('\n', pos);
    if (eol == std::string::npos) eol = data.size();
    std::string line = data.substr(pos, eol - pos);
    pos = eol + 1;
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return line;
  };
  if (nextLine() != "ply") throwFileError(path, 1, "not a PLY file (first line is not 'ply')");
  bool binary = false, in_vertex = false, vertex_done = false, have_format = false;
  size_t vertices = 0;
  std::vector<char> types;
  std::vector<int> sizes;
  std::vector<std::string> names;
  for (;;) {
    const std::string line = nextLine();
    const std::vector<std::string> w = splitWords(line);
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header") break;
    if (w[0] == "format") {
      if (w.size() != 3) throwFileError(path, lineno, "bad format line");
      if (w[1] == "binary_little_endian") binary = true;
      else if (w[1] == "ascii") binary = false;
      else throwFileError(path, lineno, "unsupported PLY format '" + w[1] + "'");
      have_format = true;
    } else if (w[0] == "element") {
      if (w.size() != 3) throwFileError(path, lineno, "bad element line");
      if (in_vertex) vertex_done = true;
      in_vertex = false;
      if (w[1] == "vertex") {
        if (!types.empty() || vertex_done) throwFileError(path, lineno, "duplicate vertex element");
        if (!parseSize(w[2], vertices)) throwFileError(path, lineno, "bad vertex count '" + w[2] + "'");
        in_vertex = true;
      } else if (!vertex_done) {
        throwFileError(path, lineno, "the vertex element must come first");
      }
    } else if (w[0] == "property") {
      if (!in_vertex) continue;
      char t = 0;
      int s = 0;
      if (w.size() != 3 || !plyType(w[1], t, s))
        throwFileError(path, lineno, "unsupported vertex property '" + line + "'");
      types.push_back(t);
      sizes.push_back(s);
      names.push_back(w[2]);
    } else {
      throwFileError(path, lineno, "unknown header line '" + line + "'");
    }
  }
  if (!have_format) throwFileError(path, 0, "header has no format line");
  int ix = -1, iy = -1, iz = -1, ii = -1;
  std::vector<size_t> offset(names.size());
  size_t stride = 0;
  for (size_t f = 0; f < names.size(); ++f) {
    offset[f] = stride;
    stride += sizes[f];
    int* slot = names[f] == "x" ? &ix : names[f] == "y" ? &iy : names[f] == "z" ? &iz : names[f] == "intensity" ? &ii : nullptr;
    if (slot) *slot = static_cast<int>(f);
  }
  if (ix < 0 || iy < 0 || iz < 0) throwFileError(path, 0, "vertex element lacks x, y or z");
  PointCloud cloud;
  size_t dropped = 0;
  const size_t available = data.size() - std::min(pos, data.size());
  if (binary) {
    if (recordsIn(available, stride) < vertices)
      throwFileError(path, 0, "binary data is truncated: " + std::to_string(vertices) + " vertices of " +
                                  std::to_string(stride) + " bytes announced, found " + std::to_string(available) + " bytes");
    cloud.reserve(vertices);
    for (size_t i = 0; i < vertices; ++i) {
      const char* row = data.data() + pos + i * stride;
      double x = 0, y = 0, z = 0, in = 0;
      scalarFromBytes(row + offset[ix], types[ix], sizes[ix], x);
      scalarFromBytes(row + offset[iy], types[iy], sizes[iy], y);
      scalarFromBytes(row + offset[iz], types[iz], sizes[iz], z);
      if (ii >= 0) scalarFromBytes(row + offset[ii], types[ii], sizes[ii], in);
      addPoint(cloud, dropped, x, y, z, in);
    }
  } else {
    cloud.reserve(plausiblePoints(vertices, available, 2 * names.size()));
    for (size_t i = 0; i < vertices;) {
      if (pos >= data.size()) throwFileError(path, lineno, "ascii data ends after " + std::to_string(i) + " vertices");
      const std::vector<std::string> w = splitWords(nextLine());
      if (w.empty()) continue;
      if (w.size() != names.size())
        throwFileError(path, lineno, "expected " + std::to_string(names.size()) + " values, found " + std::to_string(w.size()));
      double v[4] = {0, 0, 0, 0};
      const int want[4] = {ix, iy, iz, ii};
      for (int k = 0; k < 4; ++k)
        if (want[k] >= 0 && !parseDouble(w[want[k]], v[k])) throwFileError(path, lineno, "bad number '" + w[want[k]] + "'");
      addPoint(cloud, dropped, v[0], v[1], v[2], v[3]);
      ++i;
    }
  }
  return cloud;
}

PointCloud readPointFile(const std::string& path) {
  auto endsWith = [&](const char* ext) {
    const size_t n = std::strlen(ext);
    return path.size() >= n && path.compare(path.size() - n, n, ext) == 0;
  };
  if (endsWith(".pcd")) return readPcd(path).cloud;
  if (endsWith(".ply")) return readPly(path);
  throwFileError(path, 0, "unknown point-cloud file type (expected .pcd or .ply)");
}

}  // namespace riw::slam
