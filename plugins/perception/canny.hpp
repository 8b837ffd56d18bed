#pragma once
// Canny edge detector for the small 8-bit dilated-depth image, allocation-free after
// construction: the same output, pixel for pixel, as
//   cv::Canny(src, dst, low, high)   // apertureSize 3, L2gradient false (OpenCV 4.6)
// (tests compare the two on synthetic and real frames). cv::Canny allocates its gradient
// images, magnitude ring, map and stack on every call; this keeps them here, allocated
// once.
//
// The semantics reproduced (opencv modules/imgproc/src/canny.cpp):
//   - thresholds swapped when low > high, then floored to integers;
//   - dx, dy: 3x3 Sobel (CV_16S) with BORDER_REPLICATE;
//   - magnitude |dx| + |dy| (int), zero outside the image;
//   - non-maximum suppression in four sectors with tan(22.5 deg) in Q15
//     (TG22 = 13573): horizontal  m >  left  and m >= right,
//                     vertical    m >  above and m >= below,
//                     diagonal    m >  the two diagonal neighbours (strict), the
//                                 diagonal chosen by the sign of dx * dy;
//     a pixel is a candidate when m > low and it passes, strong when also m > high;
//   - hysteresis: candidates 8-connected to a strong pixel through candidates become
//     edges (the outcome does not depend on the visiting order);
//   - output 255 on edges, 0 elsewhere.
#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

namespace kestrel::perception {

class Canny8u {
 public:
  // Scratch for images of width x height (both >= 1), allocated here once.
  Canny8u(int width, int height);

  // src: CV_8UC1 of the constructed size; dst: CV_8UC1 of the same size (preallocated,
  // distinct from src). No allocation, no locking, no I/O.
  void run(const cv::Mat& src, double low_threshold, double high_threshold, cv::Mat& dst);

  int width() const { return width_; }
  int height() const { return height_; }

 private:
  int width_, height_;
  int padded_width_;                   // width + 2: one border column each side
  std::vector<std::uint8_t> padded_;   // the source with its border replicated
  std::vector<std::int16_t> dx_, dy_;  // width x height
  std::vector<std::int32_t> mag_;      // padded: zero border
  std::vector<std::uint8_t> map_;      // padded: 0 candidate, 1 not an edge, 2 edge
  std::vector<std::int32_t> stack_;    // map indices of edges still to spread from
};

}  // namespace kestrel::perception
