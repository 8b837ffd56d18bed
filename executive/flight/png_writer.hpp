#pragma once
// A small PNG writer for the program's pictures (flight pictures, eval plots), so the
// `kestrel` binary does not link libopencv_imgcodecs, whose many dependencies (GDAL,
// GDCM, libde265, ...) would be loaded and initialised at every process start, i.e. at
// every flight of a sweep (measured, with the command: docs/build.md). zlib does the
// deflate; the file is standard PNG (8-bit grey, RGB or RGBA, not interlaced), so
// cv::imread and every viewer read it.
#include <opencv2/core.hpp>
#include <string>

namespace kestrel::flight {

// Writes an 8-bit image as a PNG file: CV_8UC1 (grey), CV_8UC3 (OpenCV's BGR order,
// stored as RGB) or CV_8UC4 (BGRA, stored as RGBA). Pixels round-trip exactly through
// cv::imread. Throws ConfigError naming the path when the type is not one of those or
// the file cannot be written.
void write_png(const cv::Mat& image, const std::string& path);

}  // namespace kestrel::flight
