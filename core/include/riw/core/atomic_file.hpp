#pragma once
// Every output file goes through here: written to "<path>.tmp.<pid>" and renamed into place,
// so a reader never sees half a file and a crash leaves the old file (or none) behind.
#include <opencv2/core.hpp>

#include <functional>
#include <ostream>
#include <string>

namespace riw {

/// Calls write(stream) on a temporary file next to `path`, then renames it to `path`.
/// Creates missing parent directories. Throws riw::Error naming the file on failure.
void writeFileAtomic(const std::string& path, const std::function<void(std::ostream&)>& write,
                     bool binary = false);
/// Writes raw bytes atomically.
void writeBytesAtomic(const std::string& path, const void* data, size_t size);
/// Writes an image (PNG etc. by extension) atomically through OpenCV's encoder.
void writeImageAtomic(const std::string& path, const cv::Mat& image);
/// Creates a directory and its parents; throws riw::Error when it cannot be created/written.
void ensureDirectory(const std::string& dir);

}  // namespace riw
