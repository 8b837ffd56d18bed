#include "executive/flight/png_writer.hpp"

#include <zlib.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <vector>

#include "executive/base/error.hpp"

namespace kestrel::flight {
namespace {

void put_u32_be(std::vector<unsigned char>& out, std::uint32_t v) {
  out.push_back(static_cast<unsigned char>(v >> 24));
  out.push_back(static_cast<unsigned char>(v >> 16));
  out.push_back(static_cast<unsigned char>(v >> 8));
  out.push_back(static_cast<unsigned char>(v));
}

// A chunk is length, 4-byte type, data, CRC-32 over type and data (PNG spec, 5.3).
void put_chunk(std::vector<unsigned char>& out, const char (&type)[5], const unsigned char* data,
               std::size_t size) {
  put_u32_be(out, static_cast<std::uint32_t>(size));
  const std::size_t type_at = out.size();
  out.insert(out.end(), type, type + 4);
  out.insert(out.end(), data, data + size);
  const uLong crc = crc32(0L, out.data() + type_at, static_cast<uInt>(4 + size));
  put_u32_be(out, static_cast<std::uint32_t>(crc));
}

// PNG colour type (spec 11.2.2) for a channel count: 0 grey, 2 RGB, 6 RGBA.
int colour_type(int channels) { return channels == 1 ? 0 : channels == 3 ? 2 : 6; }

// The scanlines, each with filter byte 1 ("Sub": a byte minus the same channel of the
// pixel to its left), which makes the flat-coloured plots compress well; channels are
// reordered from OpenCV's BGR(A) to PNG's RGB(A).
std::vector<unsigned char> filtered_scanlines(const cv::Mat& image) {
  const int channels = image.channels();
  const std::size_t row_bytes = static_cast<std::size_t>(image.cols) * channels;
  std::vector<unsigned char> raw((row_bytes + 1) * image.rows);
  std::array<int, 4> source_channel = {0, 1, 2, 3};
  if (channels >= 3) source_channel = {2, 1, 0, 3};
  std::vector<unsigned char> row(row_bytes);
  for (int y = 0; y < image.rows; ++y) {
    const unsigned char* src = image.ptr<unsigned char>(y);
    for (int x = 0; x < image.cols; ++x)
      for (int c = 0; c < channels; ++c)
        row[x * channels + c] = src[x * channels + source_channel[c]];
    unsigned char* dst = raw.data() + y * (row_bytes + 1);
    dst[0] = 1;
    for (std::size_t i = 0; i < row_bytes; ++i)
      dst[1 + i] = static_cast<unsigned char>(
          row[i] - (i >= static_cast<std::size_t>(channels) ? row[i - channels] : 0));
  }
  return raw;
}

}  // namespace

void write_png(const cv::Mat& image, const std::string& path) {
  if (image.depth() != CV_8U ||
      (image.channels() != 1 && image.channels() != 3 && image.channels() != 4) || image.empty())
    throw ConfigError(path +
                      ": cannot write picture: need a non-empty 8-bit grey, BGR or BGRA image");

  const std::vector<unsigned char> raw = filtered_scanlines(image);
  uLongf packed_size = compressBound(static_cast<uLong>(raw.size()));
  std::vector<unsigned char> packed(packed_size);
  if (compress2(packed.data(), &packed_size, raw.data(), static_cast<uLong>(raw.size()),
                Z_DEFAULT_COMPRESSION) != Z_OK)
    throw ConfigError(path + ": cannot write picture: zlib compression failed");

  std::vector<unsigned char> file = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::vector<unsigned char> header;
  put_u32_be(header, static_cast<std::uint32_t>(image.cols));
  put_u32_be(header, static_cast<std::uint32_t>(image.rows));
  header.push_back(8);  // bits per channel
  header.push_back(static_cast<unsigned char>(colour_type(image.channels())));
  header.push_back(0);  // compression: deflate
  header.push_back(0);  // filter method 0 (per-row filter byte)
  header.push_back(0);  // not interlaced
  put_chunk(file, "IHDR", header.data(), header.size());
  put_chunk(file, "IDAT", packed.data(), packed_size);
  put_chunk(file, "IEND", nullptr, 0);

  const std::unique_ptr<std::FILE, int (*)(std::FILE*)> out(std::fopen(path.c_str(), "wb"),
                                                            &std::fclose);
  if (!out) throw ConfigError(path + ": cannot write picture: cannot open the file");
  if (std::fwrite(file.data(), 1, file.size(), out.get()) != file.size() ||
      std::fflush(out.get()) != 0)
    throw ConfigError(path + ": cannot write picture: write failed");
}

}  // namespace kestrel::flight
