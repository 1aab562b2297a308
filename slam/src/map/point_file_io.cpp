// PCD and PLY through PCL's I/O (pcl::PCDReader/PCDWriter, pcl::PLYReader/PLYWriter), so files
// from PCL, CloudCompare and the DynamicMap_Benchmark tools open as they are. PCL decodes and
// encodes the data; the headers are validated first (point_file_header.hpp) because PCL trusts
// the sizes a file announces.
#include "point_file_header.hpp"

#include <riw/core/atomic_file.hpp>
#include <riw/core/error.hpp>
#include <riw/slam/map/point_file_io.hpp>

#include <pcl/PCLPointCloud2.h>
#include <pcl/common/io.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <sstream>

namespace riw::slam {
namespace {

/// A PCL-written file next to `path`, removed when done.
struct ScratchFile {
  std::string path;
  explicit ScratchFile(const std::string& target) : path(target + ".pcl." + std::to_string(::getpid()) + ".tmp") {}
  ~ScratchFile() {
    std::error_code ec;
    std::filesystem::remove(path, ec);
  }
};

pcl::PCLPointField floatField(const std::string& name, uint32_t offset) {
  pcl::PCLPointField f;
  f.name = name;
  f.offset = offset;
  f.datatype = pcl::PCLPointField::FLOAT32;
  f.count = 1;
  return f;
}

/// x y z [intensity] as float32, one row.
pcl::PCLPointCloud2 toBlob(const PointCloud& cloud, bool intensity) {
  pcl::PCLPointCloud2 blob;
  blob.fields = {floatField("x", 0), floatField("y", 4), floatField("z", 8)};
  if (intensity) blob.fields.push_back(floatField("intensity", 12));
  blob.point_step = intensity ? 16 : 12;
  blob.width = static_cast<uint32_t>(cloud.size());
  blob.height = 1;
  blob.row_step = blob.point_step * blob.width;
  blob.is_dense = true;
  blob.data.resize(static_cast<size_t>(blob.row_step));
  uint8_t* out = blob.data.data();
  for (size_t i = 0; i < cloud.size(); ++i, out += blob.point_step) {
    std::memcpy(out, cloud.xyz[i].data(), 12);
    if (intensity) {
      const float v = i < cloud.intensity.size() ? cloud.intensity[i] : 0.f;
      std::memcpy(out + 12, &v, 4);
    }
  }
  return blob;
}

double scalarAt(const uint8_t* p, uint8_t datatype) {
  auto get = [p](auto v) {
    std::memcpy(&v, p, sizeof v);
    return static_cast<double>(v);
  };
  switch (datatype) {
    case pcl::PCLPointField::INT8: return get(int8_t{});
    case pcl::PCLPointField::UINT8: return get(uint8_t{});
    case pcl::PCLPointField::INT16: return get(int16_t{});
    case pcl::PCLPointField::UINT16: return get(uint16_t{});
    case pcl::PCLPointField::INT32: return get(int32_t{});
    case pcl::PCLPointField::UINT32: return get(uint32_t{});
    case pcl::PCLPointField::FLOAT32: return get(float{});
    case pcl::PCLPointField::FLOAT64: return get(double{});
    case pcl::PCLPointField::INT64: return get(int64_t{});
    case pcl::PCLPointField::UINT64: return get(uint64_t{});
    default: return 0.0;
  }
}

uint8_t pclDatatype(const detail::ScalarField& f) {
  switch (f.type) {
    case 'F': return f.size == 4 ? pcl::PCLPointField::FLOAT32 : pcl::PCLPointField::FLOAT64;
    case 'U':
      return f.size == 1 ? pcl::PCLPointField::UINT8 : f.size == 2 ? pcl::PCLPointField::UINT16
           : f.size == 4 ? pcl::PCLPointField::UINT32 : pcl::PCLPointField::UINT64;
    default:
      return f.size == 1 ? pcl::PCLPointField::INT8 : f.size == 2 ? pcl::PCLPointField::INT16
           : f.size == 4 ? pcl::PCLPointField::INT32 : pcl::PCLPointField::INT64;
  }
}

/// An empty PCL cloud laid out as the (validated) header says, as PCL's readHeader leaves it.
pcl::PCLPointCloud2 blobFor(const detail::PcdHeader& h) {
  pcl::PCLPointCloud2 blob;
  uint32_t offset = 0;
  for (const detail::ScalarField& f : h.fields) {
    pcl::PCLPointField p;
    p.name = f.name;
    p.offset = offset;
    p.datatype = pclDatatype(f);
    p.count = static_cast<uint32_t>(f.count);
    blob.fields.push_back(p);
    offset += static_cast<uint32_t>(f.size * f.count);
  }
  blob.point_step = offset;
  blob.width = static_cast<uint32_t>(h.width);
  blob.height = static_cast<uint32_t>(h.height);
  blob.row_step = blob.point_step * blob.width;
  blob.is_dense = true;
  blob.data.resize(h.points * h.stride);
  return blob;
}

/// x y z and intensity (CloudCompare writes it as scalar_Intensity) of a decoded blob; points
/// with non-finite coordinates are dropped and counted.
PointCloud fromBlob(const std::string& path, const pcl::PCLPointCloud2& blob, size_t& dropped) {
  const pcl::PCLPointField* f[4] = {nullptr, nullptr, nullptr, nullptr};
  for (const pcl::PCLPointField& field : blob.fields) {
    const std::string& n = field.name;
    const int slot = n == "x" ? 0 : n == "y" ? 1 : n == "z" ? 2
                   : (n == "intensity" || n == "scalar_Intensity" || n == "scalar_intensity") ? 3 : -1;
    if (slot >= 0 && !f[slot]) f[slot] = &field;
  }
  if (!f[0] || !f[1] || !f[2]) throwFileError(path, 0, "PCL decoded no x, y or z field");
  const size_t n = static_cast<size_t>(blob.width) * blob.height;
  for (const pcl::PCLPointField* field : f) {
    const size_t bytes = field ? static_cast<size_t>(pcl::getFieldSize(field->datatype)) : 0;
    if (field && (bytes == 0 || field->offset + bytes > blob.point_step))
      throwFileError(path, 0, "PCL decoded field '" + field->name + "' outside the point");
  }
  if (blob.data.size() / std::max<size_t>(1, blob.point_step) < n) throwFileError(path, 0, "PCL decoded too few bytes");
  PointCloud cloud;
  cloud.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* row = blob.data.data() + i * blob.point_step;
    double v[4] = {0, 0, 0, 0};
    for (int k = 0; k < 4; ++k)
      if (f[k]) v[k] = scalarAt(row + f[k]->offset, f[k]->datatype);
    const Eigen::Vector3f p(static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]));
    if (!p.allFinite()) {
      ++dropped;
      continue;
    }
    cloud.push(p, static_cast<float>(v[3]));
  }
  return cloud;
}

std::string formatFloat(double v) {
  std::ostringstream os;
  os.precision(9);
  os << v;
  return os.str();
}

/// The file PCL wrote, with our comment lines after its first line (PCL writes none) and the
/// viewpoint at 9 significant digits (PCL prints 6: millimetres lost a kilometre out).
std::string finishHeader(std::string bytes, const PcdWriteOptions& options) {
  const size_t vp = bytes.find("\nVIEWPOINT ");
  const size_t data = bytes.find("\nDATA ");
  if (vp != std::string::npos && (data == std::string::npos || vp < data)) {
    const size_t end = bytes.find('\n', vp + 1);
    const Eigen::Quaterniond& q = options.viewpoint.quaternion();
    const Eigen::Vector3d& t = options.viewpoint.translation();
    bytes.replace(vp + 1, end - vp - 1,
                  "VIEWPOINT " + formatFloat(t.x()) + " " + formatFloat(t.y()) + " " + formatFloat(t.z()) + " " +
                      formatFloat(q.w()) + " " + formatFloat(q.x()) + " " + formatFloat(q.y()) + " " + formatFloat(q.z()));
  }
  if (options.comments.empty()) return bytes;
  std::string lines;
  for (const std::string& c : options.comments) lines += "# " + c + "\n";
  const size_t first = bytes.find('\n');
  bytes.insert(first == std::string::npos ? 0 : first + 1, lines);
  return bytes;
}

}  // namespace

PcdEncoding parsePcdEncoding(const std::string& name) {
  if (name == "binary") return PcdEncoding::kBinary;
  if (name == "ascii") return PcdEncoding::kAscii;
  if (name == "binary_compressed") return PcdEncoding::kBinaryCompressed;
  throw Error("unknown PCD encoding '" + name + "' (known: binary, ascii, binary_compressed)");
}

void writePcd(const std::string& path, const PointCloud& cloud, const PcdWriteOptions& options) {
  for (const std::string& c : options.comments)
    if (c.find('\n') != std::string::npos) throw Error("writePcd: comment lines must not contain newlines");
  const pcl::PCLPointCloud2 blob = toBlob(cloud, options.intensity);
  const Eigen::Vector4f origin(static_cast<float>(options.viewpoint.translation().x()),
                               static_cast<float>(options.viewpoint.translation().y()),
                               static_cast<float>(options.viewpoint.translation().z()), 0.f);
  const Eigen::Quaternionf orientation = options.viewpoint.quaternion().cast<float>();
  pcl::PCDWriter writer;
  std::string bytes;
  if (cloud.empty() || options.encoding == PcdEncoding::kBinary) {
    // PCL's header and the blob's bytes: PCL's own file writer refuses empty clouds and, for a
    // PCLPointCloud2, pads the file with (4096 - header size) zero bytes (PCL 1.13).
    bytes = writer.generateHeaderBinary(blob, origin, orientation) + "DATA binary\n";
    bytes.append(reinterpret_cast<const char*>(blob.data.data()), blob.data.size());
  } else if (options.encoding == PcdEncoding::kBinaryCompressed) {
    std::ostringstream os;
    if (writer.writeBinaryCompressed(os, blob, origin, orientation) != 0)
      throwFileError(path, 0, "PCL could not compress the cloud");
    bytes = os.str();
  } else {
    const ScratchFile scratch(path);
    if (writer.writeASCII(scratch.path, blob, origin, orientation, 8) != 0)
      throwFileError(path, 0, "PCL could not write the cloud");
    bytes = detail::readWholeFile(scratch.path);
  }
  bytes = finishHeader(std::move(bytes), options);
  writeBytesAtomic(path, bytes.data(), bytes.size());
}

PcdFile readPcd(const std::string& path) {
  const std::string data = detail::readWholeFile(path);
  const detail::PcdHeader header = detail::parsePcdHeader(path, data);
  detail::validatePcdData(path, data, header);
  PcdFile file;
  file.viewpoint = header.viewpoint;
  file.comments = header.comments;
  file.has_intensity = header.has_intensity;
  for (const auto& f : header.fields) file.fields.push_back(f.name);
  file.encoding = header.encoding;
  if (header.points == 0) return file;
  // PCL decodes the body from our header: its own header parser crashes on a line of blanks
  // (PCL 1.13; PcdIo.BlankHeaderLinesHugeCountsAndLongNumbersAreErrorsNotCrashes).
  pcl::PCLPointCloud2 blob = blobFor(header);
  pcl::PCDReader reader;
  int rc = -1;
  if (header.encoding == "ascii") {
    std::istringstream body(data.substr(header.data_offset));
    rc = reader.readBodyASCII(body, blob, pcl::PCDReader::PCD_V7);
  } else {
    rc = reader.readBodyBinary(reinterpret_cast<const unsigned char*>(data.data()), blob, pcl::PCDReader::PCD_V7,
                               header.encoding == "binary_compressed", static_cast<unsigned int>(header.data_offset));
  }
  if (rc < 0) throwFileError(path, header.data_line + 1, "PCL could not decode the " + header.encoding + " data");
  file.cloud = fromBlob(path, blob, file.non_finite_dropped);
  return file;
}

void writePly(const std::string& path, const PointCloud& cloud) {
  const ScratchFile scratch(path);
  const pcl::PCLPointCloud2 blob = toBlob(cloud, true);
  if (pcl::PLYWriter().writeBinary(scratch.path, blob, Eigen::Vector4f::Zero(), Eigen::Quaternionf::Identity(),
                                   /*use_camera=*/false) != 0)
    throwFileError(path, 0, "PCL could not write the cloud");
  const std::string bytes = detail::readWholeFile(scratch.path);
  writeBytesAtomic(path, bytes.data(), bytes.size());
}

PointCloud readPly(const std::string& path) {
  const std::string data = detail::readWholeFile(path);
  const detail::PlyHeader header = detail::parsePlyHeader(path, data);
  detail::validatePlyData(path, data, header);
  if (header.vertices == 0) return {};
  pcl::PCLPointCloud2 blob;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int version = 0;
  if (pcl::PLYReader().read(path, blob, origin, orientation, version) < 0)
    throwFileError(path, 0, "PCL could not decode the " + header.format + " data");
  size_t dropped = 0;
  return fromBlob(path, blob, dropped);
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
