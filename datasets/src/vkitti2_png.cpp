// instancegt PNGs: 8-bit indexed PNGs whose palette index is the instance id. OpenCV expands
// palettes to colours, so these go through libpng directly. libpng reports errors by longjmp:
// the functions below keep every object with a destructor outside the setjmp scope.
#include <riw/core/atomic_file.hpp>
#include <riw/core/error.hpp>
#include <riw/datasets/vkitti2.hpp>

#include <png.h>

#include <cstring>
#include <fstream>
#include <iterator>

namespace riw::vkitti2 {

namespace {

struct PngError {
  char message[256] = "unknown libpng error";
};

void onPngError(png_structp png, png_const_charp msg) {
  auto* err = static_cast<PngError*>(png_get_error_ptr(png));
  std::snprintf(err->message, sizeof(err->message), "%s", msg);
  png_longjmp(png, 1);
}
void onPngWarning(png_structp, png_const_charp) {}

struct MemoryReader {
  const unsigned char* data;
  size_t size, pos;
};
void readFromMemory(png_structp png, png_bytep out, png_size_t n) {
  auto* r = static_cast<MemoryReader*>(png_get_io_ptr(png));
  if (r->pos + n > r->size) png_error(png, "file is truncated");
  std::memcpy(out, r->data + r->pos, n);
  r->pos += n;
}

struct Decoded {
  png_uint_32 width = 0, height = 0;
  int bit_depth = 0, color_type = 0;
  std::vector<unsigned char> pixels;  // rows of width * (bit_depth == 16 ? 2 : 1) bytes
};

/// Decodes an indexed or grey PNG to one sample per pixel (indices unexpanded). Returns false and
/// fills err on failure. `out` must outlive the call (it is filled inside the setjmp scope).
bool decodeIndexed(const std::vector<unsigned char>& bytes, Decoded& out, PngError& err) {
  if (bytes.size() < 8 || png_sig_cmp(bytes.data(), 0, 8) != 0) {
    std::snprintf(err.message, sizeof(err.message), "not a PNG file");
    return false;
  }
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &err, onPngError, onPngWarning);
  if (!png) return false;
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    return false;
  }
  MemoryReader reader{bytes.data(), bytes.size(), 0};
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_set_read_fn(png, &reader, readFromMemory);
  png_read_info(png, info);
  out.width = png_get_image_width(png, info);
  out.height = png_get_image_height(png, info);
  out.bit_depth = png_get_bit_depth(png, info);
  out.color_type = png_get_color_type(png, info);
  if (out.color_type != PNG_COLOR_TYPE_PALETTE && out.color_type != PNG_COLOR_TYPE_GRAY)
    png_error(png, "instance image must be an indexed or grey PNG");
  if (out.bit_depth < 8) {
    if (out.color_type == PNG_COLOR_TYPE_GRAY) png_set_expand_gray_1_2_4_to_8(png);
    else png_set_packing(png);  // one index per byte, values unchanged
  }
  if (out.bit_depth == 16) png_set_swap(png);  // host (little-endian) order for CV_16U
  png_read_update_info(png, info);
  const size_t row_bytes = png_get_rowbytes(png, info);
  out.pixels.resize(row_bytes * out.height);
  for (png_uint_32 y = 0; y < out.height; ++y) png_read_row(png, out.pixels.data() + y * row_bytes, nullptr);
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}

void appendToVector(png_structp png, png_bytep data, png_size_t n) {
  auto* out = static_cast<std::vector<unsigned char>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + n);
}
void flushNothing(png_structp) {}

/// Encodes 8-bit indices with a palette; returns false and fills err on failure.
bool encodeIndexed(const std::vector<unsigned char>& indices, int width, int height,
                   const std::vector<png_color>& palette, std::vector<unsigned char>& out, PngError& err) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &err, onPngError, onPngWarning);
  if (!png) return false;
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_set_write_fn(png, &out, appendToVector, flushNothing);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8,
               PNG_COLOR_TYPE_PALETTE, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_PLTE(png, info, palette.data(), static_cast<int>(palette.size()));
  png_write_info(png, info);
  for (int y = 0; y < height; ++y)
    png_write_row(png, const_cast<png_bytep>(indices.data() + static_cast<size_t>(y) * width));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

/// A distinct colour per index (0 black), for viewers; readers use the index only.
std::vector<png_color> instancePalette() {
  std::vector<png_color> p(256);
  p[0] = {0, 0, 0};
  for (int i = 1; i < 256; ++i) {
    const unsigned h = static_cast<unsigned>(i) * 2654435761u;
    p[i] = {static_cast<png_byte>(64 + (h >> 8) % 192), static_cast<png_byte>(64 + (h >> 16) % 192),
            static_cast<png_byte>(64 + (h >> 24) % 192)};
  }
  return p;
}

}  // namespace

cv::Mat readInstancePng(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throwFileError(path, 0, "cannot open instance image");
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Decoded d;
  PngError err;
  if (!decodeIndexed(bytes, d, err)) throwFileError(path, 0, err.message);
  cv::Mat ids(static_cast<int>(d.height), static_cast<int>(d.width), CV_16UC1);
  const size_t row_bytes = d.pixels.size() / std::max<png_uint_32>(1, d.height);
  for (int y = 0; y < ids.rows; ++y) {
    const unsigned char* src = d.pixels.data() + y * row_bytes;
    auto* dst = ids.ptr<uint16_t>(y);
    if (d.bit_depth == 16) std::memcpy(dst, src, 2 * static_cast<size_t>(ids.cols));
    else
      for (int x = 0; x < ids.cols; ++x) dst[x] = src[x];
  }
  return ids;
}

void writeInstancePng(const std::string& path, const cv::Mat& ids) {
  if (ids.empty() || ids.channels() != 1 || (ids.depth() != CV_8U && ids.depth() != CV_16U))
    throwFileError(path, 0, "instance ids must be a non-empty CV_8UC1 or CV_16UC1 image");
  cv::Mat ids16;
  ids.convertTo(ids16, CV_16U);
  double max_id = 0;
  cv::minMaxLoc(ids16, nullptr, &max_id);
  if (max_id > 255) throwFileError(path, 0, "instance id " + std::to_string(static_cast<int>(max_id)) + " does not fit an 8-bit indexed PNG");
  std::vector<unsigned char> indices(static_cast<size_t>(ids16.rows) * ids16.cols);
  for (int y = 0; y < ids16.rows; ++y)
    for (int x = 0; x < ids16.cols; ++x) indices[static_cast<size_t>(y) * ids16.cols + x] = static_cast<unsigned char>(ids16.at<uint16_t>(y, x));
  std::vector<unsigned char> bytes;
  PngError err;
  if (!encodeIndexed(indices, ids16.cols, ids16.rows, instancePalette(), bytes, err)) throwFileError(path, 0, err.message);
  writeBytesAtomic(path, bytes.data(), bytes.size());
}

}  // namespace riw::vkitti2
