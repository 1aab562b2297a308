// Virtual KITTI 2 textgt files: one header line, then space-separated rows.
#include <riw/core/atomic_file.hpp>
#include <riw/core/error.hpp>
#include <riw/core/rotation_check.hpp>
#include <riw/datasets/vkitti2.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace riw::vkitti2 {

namespace {

const char* const kBBoxHeader =
    "frame cameraID trackID left right top bottom number_pixels truncation_ratio occupancy_ratio isMoving";
const char* const kPoseHeader =
    "frame cameraID trackID alpha width height length world_space_X world_space_Y world_space_Z "
    "rotation_world_space_y rotation_world_space_x rotation_world_space_z camera_space_X camera_space_Y "
    "camera_space_Z rotation_camera_space_y rotation_camera_space_x rotation_camera_space_z";
const char* const kInfoHeader = "trackID label model color";
const char* const kIntrinsicHeader = "frame cameraID K[0,0] K[1,1] K[0,2] K[1,2]";
const char* const kExtrinsicHeader =
    "frame cameraID r1,1 r1,2 r1,3 t1 r2,1 r2,2 r2,3 t2 r3,1 r3,2 r3,3 t3 0 0 0 1";

std::vector<std::string> split(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> tokens;
  std::string tok;
  while (in >> tok) tokens.push_back(tok);
  return tokens;
}

/// A parsed table: the rows (tokens) with their line numbers. Checks header and column count.
struct Table {
  std::string path;
  std::vector<std::vector<std::string>> rows;
  std::vector<long> lines;
};

Table readTable(const std::string& path, const char* header) {
  std::ifstream in(path);
  if (!in) throwFileError(path, 0, "cannot open file");
  const std::vector<std::string> expected = split(header);
  Table t;
  t.path = path;
  std::string line;
  long lineno = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++lineno;
    std::vector<std::string> tok = split(line);
    if (tok.empty()) continue;
    if (!have_header) {
      if (tok != expected) throwFileError(path, lineno, std::string("expected the header '") + header + "'");
      have_header = true;
      continue;
    }
    if (tok.size() != expected.size())
      throwFileError(path, lineno, "expected " + std::to_string(expected.size()) + " columns, found " +
                                       std::to_string(tok.size()));
    t.rows.push_back(std::move(tok));
    t.lines.push_back(lineno);
  }
  if (!have_header) throwFileError(path, 0, "empty file (no header line)");
  return t;
}

double toDouble(const Table& t, size_t r, size_t c) {
  const std::string& s = t.rows[r][c];
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0' || !std::isfinite(v))
    throwFileError(t.path, t.lines[r], "column " + std::to_string(c + 1) + ": not a finite number: '" + s + "'");
  return v;
}

long toInt(const Table& t, size_t r, size_t c) {
  const std::string& s = t.rows[r][c];
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (end == s.c_str() || *end != '\0')
    throwFileError(t.path, t.lines[r], "column " + std::to_string(c + 1) + ": not an integer: '" + s + "'");
  return v;
}

long toNonNegative(const Table& t, size_t r, size_t c) {
  const long v = toInt(t, r, c);
  if (v < 0) throwFileError(t.path, t.lines[r], "column " + std::to_string(c + 1) + ": negative value " + std::to_string(v));
  return v;
}

bool toBool(const Table& t, size_t r, size_t c) {
  const std::string& s = t.rows[r][c];
  if (s == "True" || s == "true" || s == "1") return true;
  if (s == "False" || s == "false" || s == "0") return false;
  throwFileError(t.path, t.lines[r], "column " + std::to_string(c + 1) + ": expected True or False, found '" + s + "'");
}

/// %.10g keeps a double to 10 significant digits (the release files use 7).
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.10g", v);
  return buf;
}

void writeTable(const std::string& path, const char* header, const std::vector<std::string>& lines) {
  writeFileAtomic(path, [&](std::ostream& out) {
    out << header << '\n';
    for (const auto& l : lines) out << l << '\n';
  });
}

}  // namespace

Eigen::Matrix3d rotationFromEuler(double ry, double rx, double rz) {
  return (Eigen::AngleAxisd(ry, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(rx, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(rz, Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

Eigen::Vector3d eulerFromRotation(const Eigen::Matrix3d& R) {
  // R = Ry(a) Rx(b) Rz(c):  R(1,2) = -sin b,  R(0,2) = sin a cos b,  R(2,2) = cos a cos b,
  // R(1,0) = cos b sin c,  R(1,1) = cos b cos c.
  const double sb = std::max(-1.0, std::min(1.0, -R(1, 2)));
  const double b = std::asin(sb);
  if (std::abs(sb) < 1.0 - 1e-12) return {std::atan2(R(0, 2), R(2, 2)), b, std::atan2(R(1, 0), R(1, 1))};
  // Gimbal lock (b = +-pi/2): only a -+ c is defined; put it all in a.
  const double a = sb > 0 ? std::atan2(R(0, 1), R(0, 0)) : std::atan2(-R(0, 1), R(0, 0));
  return {a, b, 0.0};
}

SE3 ObjectPose::worldPose() const {
  return SE3(rotationFromEuler(world_rotation[0], world_rotation[1], world_rotation[2]), world_position);
}
SE3 ObjectPose::cameraPose() const {
  return SE3(rotationFromEuler(camera_rotation[0], camera_rotation[1], camera_rotation[2]), camera_position);
}

std::vector<BBox> readBBoxes(const std::string& path) {
  const Table t = readTable(path, kBBoxHeader);
  std::vector<BBox> out(t.rows.size());
  for (size_t r = 0; r < t.rows.size(); ++r) {
    BBox& b = out[r];
    b.line = t.lines[r];
    b.frame = static_cast<int>(toNonNegative(t, r, 0));
    b.camera = static_cast<int>(toNonNegative(t, r, 1));
    b.track = static_cast<int>(toNonNegative(t, r, 2));
    b.left = static_cast<int>(toInt(t, r, 3));
    b.right = static_cast<int>(toInt(t, r, 4));
    b.top = static_cast<int>(toInt(t, r, 5));
    b.bottom = static_cast<int>(toInt(t, r, 6));
    b.number_pixels = toNonNegative(t, r, 7);
    b.truncation_ratio = toDouble(t, r, 8);
    b.occupancy_ratio = toDouble(t, r, 9);
    b.is_moving = toBool(t, r, 10);
    if (b.right < b.left || b.bottom < b.top) throwFileError(path, b.line, "empty box (right < left or bottom < top)");
  }
  return out;
}

void writeBBoxes(const std::string& path, const std::vector<BBox>& rows) {
  std::vector<std::string> lines;
  for (const BBox& b : rows) {
    std::ostringstream l;
    l << b.frame << ' ' << b.camera << ' ' << b.track << ' ' << b.left << ' ' << b.right << ' ' << b.top << ' '
      << b.bottom << ' ' << b.number_pixels << ' ' << num(b.truncation_ratio) << ' ' << num(b.occupancy_ratio) << ' '
      << (b.is_moving ? "True" : "False");
    lines.push_back(l.str());
  }
  writeTable(path, kBBoxHeader, lines);
}

std::vector<ObjectPose> readObjectPoses(const std::string& path) {
  const Table t = readTable(path, kPoseHeader);
  std::vector<ObjectPose> out(t.rows.size());
  for (size_t r = 0; r < t.rows.size(); ++r) {
    ObjectPose& p = out[r];
    p.line = t.lines[r];
    p.frame = static_cast<int>(toNonNegative(t, r, 0));
    p.camera = static_cast<int>(toNonNegative(t, r, 1));
    p.track = static_cast<int>(toNonNegative(t, r, 2));
    p.alpha = toDouble(t, r, 3);
    p.width = toDouble(t, r, 4);
    p.height = toDouble(t, r, 5);
    p.length = toDouble(t, r, 6);
    for (int k = 0; k < 3; ++k) {
      p.world_position[k] = toDouble(t, r, 7 + k);
      p.world_rotation[k] = toDouble(t, r, 10 + k);
      p.camera_position[k] = toDouble(t, r, 13 + k);
      p.camera_rotation[k] = toDouble(t, r, 16 + k);
    }
  }
  return out;
}

void writeObjectPoses(const std::string& path, const std::vector<ObjectPose>& rows) {
  std::vector<std::string> lines;
  for (const ObjectPose& p : rows) {
    std::ostringstream l;
    l << p.frame << ' ' << p.camera << ' ' << p.track << ' ' << num(p.alpha) << ' ' << num(p.width) << ' '
      << num(p.height) << ' ' << num(p.length);
    for (const Eigen::Vector3d* v : {&p.world_position, &p.world_rotation, &p.camera_position, &p.camera_rotation})
      for (int k = 0; k < 3; ++k) l << ' ' << num((*v)[k]);
    lines.push_back(l.str());
  }
  writeTable(path, kPoseHeader, lines);
}

std::vector<ObjectInfo> readInfo(const std::string& path) {
  const Table t = readTable(path, kInfoHeader);
  std::vector<ObjectInfo> out(t.rows.size());
  for (size_t r = 0; r < t.rows.size(); ++r) {
    out[r].line = t.lines[r];
    out[r].track = static_cast<int>(toNonNegative(t, r, 0));
    out[r].label = t.rows[r][1];
    out[r].model = t.rows[r][2];
    out[r].color = t.rows[r][3];
  }
  return out;
}

void writeInfo(const std::string& path, const std::vector<ObjectInfo>& rows) {
  std::vector<std::string> lines;
  for (const ObjectInfo& i : rows) {
    for (const std::string* s : {&i.label, &i.model, &i.color})
      if (s->empty() || s->find_first_of(" \t\n") != std::string::npos)
        throwFileError(path, 0, "info entries must be single words, got '" + *s + "'");
    lines.push_back(std::to_string(i.track) + ' ' + i.label + ' ' + i.model + ' ' + i.color);
  }
  writeTable(path, kInfoHeader, lines);
}

std::vector<Intrinsics> readIntrinsics(const std::string& path) {
  const Table t = readTable(path, kIntrinsicHeader);
  std::vector<Intrinsics> out(t.rows.size());
  for (size_t r = 0; r < t.rows.size(); ++r) {
    Intrinsics& k = out[r];
    k.line = t.lines[r];
    k.frame = static_cast<int>(toNonNegative(t, r, 0));
    k.camera = static_cast<int>(toNonNegative(t, r, 1));
    k.fx = toDouble(t, r, 2);
    k.fy = toDouble(t, r, 3);
    k.cx = toDouble(t, r, 4);
    k.cy = toDouble(t, r, 5);
    if (!(k.fx > 0 && k.fy > 0)) throwFileError(path, k.line, "focal lengths must be positive");
  }
  return out;
}

void writeIntrinsics(const std::string& path, const std::vector<Intrinsics>& rows) {
  std::vector<std::string> lines;
  for (const Intrinsics& k : rows)
    lines.push_back(std::to_string(k.frame) + ' ' + std::to_string(k.camera) + ' ' + num(k.fx) + ' ' + num(k.fy) +
                    ' ' + num(k.cx) + ' ' + num(k.cy));
  writeTable(path, kIntrinsicHeader, lines);
}

std::vector<Extrinsics> readExtrinsics(const std::string& path) {
  const Table t = readTable(path, kExtrinsicHeader);
  std::vector<Extrinsics> out(t.rows.size());
  for (size_t r = 0; r < t.rows.size(); ++r) {
    Extrinsics& e = out[r];
    e.line = t.lines[r];
    e.frame = static_cast<int>(toNonNegative(t, r, 0));
    e.camera = static_cast<int>(toNonNegative(t, r, 1));
    Eigen::Matrix4d m;
    for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = toDouble(t, r, 2 + i);
    if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-6)
      throwFileError(path, e.line, "last matrix row must be 0 0 0 1");
    const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
    if (const std::string why = rotationDefect(R); !why.empty()) throwFileError(path, e.line, why);
    e.T_cam_world = SE3::fromMatrix34(m.topRows<3>());
  }
  return out;
}

void writeExtrinsics(const std::string& path, const std::vector<Extrinsics>& rows) {
  std::vector<std::string> lines;
  for (const Extrinsics& e : rows) {
    const Eigen::Matrix4d m = e.T_cam_world.matrix();
    std::string l = std::to_string(e.frame) + ' ' + std::to_string(e.camera);
    for (int i = 0; i < 16; ++i) l += ' ' + num(m(i / 4, i % 4));
    lines.push_back(l);
  }
  writeTable(path, kExtrinsicHeader, lines);
}

}  // namespace riw::vkitti2
