#include <riw/core/atomic_file.hpp>
#include <riw/core/camera.hpp>
#include <riw/core/error.hpp>
#include <riw/core/rotation_check.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace riw {

std::optional<Eigen::Vector2d> PinholeCamera::project(const Eigen::Vector3d& p, double min_depth) const {
  if (!(p.z() > min_depth)) return std::nullopt;
  return Eigen::Vector2d(fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy);
}

Eigen::Vector3d PinholeCamera::backProject(double u, double v, double depth) const {
  return {(u - cx) / fx * depth, (v - cy) / fy * depth, depth};
}

bool PinholeCamera::inImage(const Eigen::Vector2d& uv, double border) const {
  return uv.x() >= border && uv.y() >= border && uv.x() <= width - 1 - border && uv.y() <= height - 1 - border;
}

Eigen::Matrix3d PinholeCamera::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

namespace {
bool parseNumbers(const std::string& text, std::vector<double>& out) {
  std::istringstream in(text);
  std::string tok;
  while (in >> tok) {
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0' || !std::isfinite(v)) return false;
    out.push_back(v);
  }
  return true;
}
}  // namespace

KittiCalibration KittiCalibration::load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throwFileError(path, 0, "cannot open calibration file");
  KittiCalibration calib;
  bool seen[5] = {false, false, false, false, false};
  std::string line;
  long lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto colon = line.find(':');
    if (colon == std::string::npos) throwFileError(path, lineno, "expected 'KEY: numbers'");
    const std::string key = line.substr(0, colon);
    int slot = -1;
    if (key == "P0") slot = 0;
    else if (key == "P1") slot = 1;
    else if (key == "P2") slot = 2;
    else if (key == "P3") slot = 3;
    else if (key == "Tr" || key == "Tr_velo_cam" || key == "Tr_velo_to_cam") slot = 4;
    else continue;  // other keys (e.g. Tr_imu_velo) are not needed
    std::vector<double> v;
    if (!parseNumbers(line.substr(colon + 1), v)) throwFileError(path, lineno, "'" + key + "' has a non-numeric value");
    if (v.size() != 12)
      throwFileError(path, lineno, "'" + key + "' expected 12 numbers, found " + std::to_string(v.size()));
    Matrix34d m;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) m(r, c) = v[r * 4 + c];
    if (slot < 4) {
      // P = K [I | t]: its left 3x3 block (K) must be invertible to back-project pixels.
      if (!(std::abs(m.leftCols<3>().determinant()) > 1e-9) || !(m(0, 0) > 0) || !(m(1, 1) > 0))
        throwFileError(path, lineno, "'" + key + "' is not a camera matrix (its 3x3 block is singular or fx, fy <= 0)");
      calib.P[slot] = m;
    } else {
      if (const std::string why = rotationDefect(m.leftCols<3>()); !why.empty())
        throwFileError(path, lineno, "'" + key + "': " + why);
      calib.T_cam0_velo = SE3::fromMatrix34(m);
    }
    seen[slot] = true;
  }
  const char* names[5] = {"P0", "P1", "P2", "P3", "Tr"};
  for (int i = 0; i < 5; ++i)
    if (!seen[i]) throwFileError(path, 0, std::string("missing '") + names[i] + ":' entry");
  return calib;
}

void KittiCalibration::save(const std::string& path) const {
  writeFileAtomic(path, [&](std::ostream& out) {
    auto row = [&](const std::string& key, const Matrix34d& m) {
      out << key << ":";
      char buf[32];
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) {
          std::snprintf(buf, sizeof(buf), " %.12e", m(r, c));
          out << buf;
        }
      out << "\n";
    };
    for (int i = 0; i < 4; ++i) row("P" + std::to_string(i), P[i]);
    row("Tr", T_cam0_velo.matrix34());
  });
}

PinholeCamera KittiCalibration::camera(int i, int width, int height) const {
  PinholeCamera cam;
  cam.fx = P[i](0, 0);
  cam.fy = P[i](1, 1);
  cam.cx = P[i](0, 2);
  cam.cy = P[i](1, 2);
  cam.width = width;
  cam.height = height;
  return cam;
}

SE3 KittiCalibration::T_cam_cam0(int i) const {
  const Eigen::Vector3d t = P[i].leftCols<3>().inverse() * P[i].col(3);
  return SE3(Eigen::Matrix3d::Identity(), t);
}

SE3 KittiCalibration::T_cam_velo(int i) const { return T_cam_cam0(i) * T_cam0_velo; }

std::optional<Eigen::Vector2d> KittiCalibration::projectVelodyne(int i, const Eigen::Vector3d& p_velo) const {
  const Eigen::Vector3d pc = T_cam0_velo * p_velo;
  const Eigen::Vector3d h = P[i] * pc.homogeneous();
  if (!(h.z() > 1e-6)) return std::nullopt;
  return Eigen::Vector2d(h.x() / h.z(), h.y() / h.z());
}

}  // namespace riw
