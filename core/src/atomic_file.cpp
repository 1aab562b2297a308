#include <riw/core/atomic_file.hpp>
#include <riw/core/error.hpp>

#include <opencv2/imgcodecs.hpp>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;

namespace riw {

namespace {
std::string tempPathFor(const std::string& path) {
  return path + ".tmp." + std::to_string(::getpid());
}
void commit(const std::string& tmp, const std::string& path) {
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throwFileError(path, 0, "cannot move output into place");
  }
}
void ensureParent(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty()) ensureDirectory(parent.string());
}
}  // namespace

void ensureDirectory(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throwFileError(dir, 0, "cannot create directory (" + ec.message() + ")");
  if (::access(dir.c_str(), W_OK) != 0) throwFileError(dir, 0, "directory is not writable");
}

void writeFileAtomic(const std::string& path, const std::function<void(std::ostream&)>& write, bool binary) {
  ensureParent(path);
  const std::string tmp = tempPathFor(path);
  {
    std::ofstream out(tmp, binary ? std::ios::binary | std::ios::trunc : std::ios::trunc);
    if (!out) throwFileError(path, 0, std::string("cannot write (") + std::strerror(errno) + ")");
    try {
      write(out);
    } catch (...) {
      out.close();
      std::error_code ec;
      fs::remove(tmp, ec);
      throw;
    }
    out.flush();
    if (!out) {
      out.close();
      std::error_code ec;
      fs::remove(tmp, ec);
      throwFileError(path, 0, "write failed (disk full?)");
    }
  }
  commit(tmp, path);
}

void writeBytesAtomic(const std::string& path, const void* data, size_t size) {
  writeFileAtomic(
      path, [&](std::ostream& out) { out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size)); },
      true);
}

void writeImageAtomic(const std::string& path, const cv::Mat& image) {
  const std::string ext = fs::path(path).extension().string();
  std::vector<uchar> bytes;
  if (image.empty()) throwFileError(path, 0, "cannot encode an empty image");
  try {
    if (!cv::imencode(ext.empty() ? ".png" : ext, image, bytes)) throwFileError(path, 0, "cannot encode image");
  } catch (const cv::Exception& e) {  // unknown extension, unsupported depth, ...
    throwFileError(path, 0, "cannot encode image (" + e.err + ")");
  }
  writeBytesAtomic(path, bytes.data(), bytes.size());
}

}  // namespace riw
