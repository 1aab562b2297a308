#include <riw/core/atomic_file.hpp>
#include <riw/core/error.hpp>
#include <riw/core/rotation_check.hpp>
#include <riw/datasets/kitti_io.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace riw::kitti {

namespace {
/// Splits a line into finite numbers; reports the first token that is not one.
bool parseLine(const std::string& line, std::vector<double>& out, std::string& bad) {
  out.clear();
  const char* p = line.c_str();
  while (*p) {
    while (*p == ' ' || *p == '\t' || *p == '\r') ++p;
    if (!*p) break;
    char* end = nullptr;
    const double v = std::strtod(p, &end);
    const char* tok_end = p;
    while (*tok_end && *tok_end != ' ' && *tok_end != '\t' && *tok_end != '\r') ++tok_end;
    if (end != tok_end || !std::isfinite(v)) {
      bad.assign(p, tok_end);
      return false;
    }
    out.push_back(v);
    p = tok_end;
  }
  return true;
}

bool blank(const std::string& line) { return line.find_first_not_of(" \t\r") == std::string::npos; }

std::vector<char> readAll(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throwFileError(path, 0, std::string("cannot open ") + what);
  std::error_code ec;  // a directory opens too, and reports a bogus size
  if (!std::filesystem::is_regular_file(path, ec)) throwFileError(path, 0, std::string("not a regular file, expected a ") + what);
  const std::streamsize n = in.tellg();
  if (n < 0) throwFileError(path, 0, std::string("cannot read ") + what + " (not a regular file?)");
  in.seekg(0);
  std::vector<char> bytes(static_cast<size_t>(n));
  if (n > 0 && !in.read(bytes.data(), n)) throwFileError(path, 0, std::string("cannot read ") + what);
  return bytes;
}
}  // namespace

std::string frameName(size_t index) {
  char buf[16];
  std::snprintf(buf, sizeof(buf), "%06zu", index);
  return buf;
}

std::vector<SE3> readPoses(const std::string& path) {
  std::ifstream in(path);
  if (!in) throwFileError(path, 0, "cannot open pose file");
  std::vector<SE3> poses;
  std::string line, bad;
  std::vector<double> v;
  long lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (blank(line)) continue;
    if (!parseLine(line, v, bad)) throwFileError(path, lineno, "not a finite number: '" + bad + "'");
    if (v.size() != 12) throwFileError(path, lineno, "expected 12 numbers, found " + std::to_string(v.size()));
    std::array<double, 12> a{};
    std::copy(v.begin(), v.end(), a.begin());
    const Eigen::Matrix3d R = (Eigen::Matrix3d() << a[0], a[1], a[2], a[4], a[5], a[6], a[8], a[9], a[10]).finished();
    if (const std::string why = rotationDefect(R); !why.empty()) throwFileError(path, lineno, why);
    poses.push_back(SE3::fromKitti(a));
  }
  return poses;
}

void writePoses(const std::string& path, const std::vector<SE3>& poses) {
  writeFileAtomic(path, [&](std::ostream& out) {
    char buf[32];
    for (const SE3& T : poses) {
      const auto v = T.toKitti();
      for (int i = 0; i < 12; ++i) {
        std::snprintf(buf, sizeof(buf), i ? " %.12e" : "%.12e", v[i]);
        out << buf;
      }
      out << '\n';
    }
  });
}

std::vector<double> readTimes(const std::string& path) {
  std::ifstream in(path);
  if (!in) throwFileError(path, 0, "cannot open times file");
  std::vector<double> times;
  std::string line, bad;
  std::vector<double> v;
  long lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (blank(line)) continue;
    if (!parseLine(line, v, bad)) throwFileError(path, lineno, "not a finite number: '" + bad + "'");
    if (v.size() != 1) throwFileError(path, lineno, "expected 1 number, found " + std::to_string(v.size()));
    times.push_back(v[0]);
  }
  return times;
}

void writeTimes(const std::string& path, const std::vector<double>& times) {
  writeFileAtomic(path, [&](std::ostream& out) {
    char buf[32];
    for (double t : times) {
      std::snprintf(buf, sizeof(buf), "%e\n", t);
      out << buf;
    }
  });
}

PointCloud readVelodyne(const std::string& path) {
  const std::vector<char> bytes = readAll(path, "velodyne scan");
  if (bytes.size() % 16 != 0)
    throwFileError(path, 0, "truncated scan: " + std::to_string(bytes.size()) + " bytes is not a multiple of 16");
  const size_t n = bytes.size() / 16;
  PointCloud cloud;
  cloud.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    float f[4];
    std::memcpy(f, bytes.data() + 16 * i, 16);
    if (!std::isfinite(f[0]) || !std::isfinite(f[1]) || !std::isfinite(f[2]) || !std::isfinite(f[3]))
      throwFileError(path, 0, "point " + std::to_string(i) + " has a non-finite value");
    cloud.push(Eigen::Vector3f(f[0], f[1], f[2]), f[3]);
  }
  return cloud;
}

void writeVelodyne(const std::string& path, const PointCloud& cloud) {
  std::vector<float> data(cloud.size() * 4);
  for (size_t i = 0; i < cloud.size(); ++i) {
    data[4 * i + 0] = cloud.xyz[i].x();
    data[4 * i + 1] = cloud.xyz[i].y();
    data[4 * i + 2] = cloud.xyz[i].z();
    data[4 * i + 3] = i < cloud.intensity.size() ? cloud.intensity[i] : 0.f;
  }
  writeBytesAtomic(path, data.data(), data.size() * sizeof(float));
}

std::vector<uint32_t> readLabels(const std::string& path, size_t expected_points) {
  const std::vector<char> bytes = readAll(path, "label file");
  if (bytes.size() % 4 != 0) throwFileError(path, 0, "truncated label file: size is not a multiple of 4");
  std::vector<uint32_t> labels(bytes.size() / 4);
  if (!labels.empty()) std::memcpy(labels.data(), bytes.data(), bytes.size());
  if (expected_points > 0 && labels.size() != expected_points)
    throwFileError(path, 0, "has " + std::to_string(labels.size()) + " labels for " + std::to_string(expected_points) + " points");
  return labels;
}

void writeLabels(const std::string& path, const std::vector<uint32_t>& labels) {
  writeBytesAtomic(path, labels.data(), labels.size() * sizeof(uint32_t));
}

}  // namespace riw::kitti
