#include "plugins/perception/canny.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <utility>

namespace kestrel::perception {

Canny8u::Canny8u(int width, int height) : width_(width), height_(height), padded_width_(width + 2) {
  if (width < 1 || height < 1)
    throw std::invalid_argument("Canny8u: image size must be >= 1 x 1 (got " +
                                std::to_string(width) + " x " + std::to_string(height) + ")");
  const auto pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  const auto padded = static_cast<std::size_t>(width + 2) * static_cast<std::size_t>(height + 2);
  padded_.resize(padded);
  dx_.resize(pixels);
  dy_.resize(pixels);
  mag_.assign(padded, 0);  // the border stays zero
  map_.assign(padded, 1);  // the border stays "not an edge", so edges never spread out
  stack_.resize(pixels);   // each pixel is pushed at most once (when it becomes an edge)
}

void Canny8u::run(const cv::Mat& src, double low_threshold, double high_threshold, cv::Mat& dst) {
  const int w = width_, h = height_, pw = padded_width_;
  // cv::Canny: swap, then cvFloor (no squaring: L1 magnitude).
  if (low_threshold > high_threshold) std::swap(low_threshold, high_threshold);
  const int low = static_cast<int>(std::floor(low_threshold));
  const int high = static_cast<int>(std::floor(high_threshold));

  // Replicated border (BORDER_REPLICATE) so the Sobel loop below has no branches.
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* in = src.ptr<std::uint8_t>(y);
    std::uint8_t* out = padded_.data() + static_cast<std::ptrdiff_t>(y + 1) * pw;
    std::copy(in, in + w, out + 1);
    out[0] = in[0];
    out[w + 1] = in[w - 1];
  }
  std::copy(padded_.data() + pw, padded_.data() + 2 * pw, padded_.data());
  std::copy(padded_.data() + static_cast<std::ptrdiff_t>(h) * pw,
            padded_.data() + static_cast<std::ptrdiff_t>(h + 1) * pw,
            padded_.data() + static_cast<std::ptrdiff_t>(h + 1) * pw);

  // Sobel 3x3 (correlation: dx = right - left, dy = below - above) and |dx| + |dy|.
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* above = padded_.data() + static_cast<std::ptrdiff_t>(y) * pw + 1;
    const std::uint8_t* row = above + pw;
    const std::uint8_t* below = row + pw;
    std::int16_t* dx = dx_.data() + static_cast<std::ptrdiff_t>(y) * w;
    std::int16_t* dy = dy_.data() + static_cast<std::ptrdiff_t>(y) * w;
    std::int32_t* mag = mag_.data() + static_cast<std::ptrdiff_t>(y + 1) * pw + 1;
    for (int x = 0; x < w; ++x) {
      const int gx = (above[x + 1] - above[x - 1]) + 2 * (row[x + 1] - row[x - 1]) +
                     (below[x + 1] - below[x - 1]);
      const int gy = (below[x - 1] + 2 * below[x] + below[x + 1]) -
                     (above[x - 1] + 2 * above[x] + above[x + 1]);
      dx[x] = static_cast<std::int16_t>(gx);
      dy[x] = static_cast<std::int16_t>(gy);
      mag[x] = std::abs(gx) + std::abs(gy);
    }
  }

  // Non-maximum suppression and the strong seeds.
  constexpr int kShift = 15;
  constexpr int kTan22 =
      static_cast<int>(0.4142135623730950488016887242097 * (1 << kShift) + 0.5);  // 13573
  int top = 0;
  for (int y = 0; y < h; ++y) {
    const std::int32_t* mag = mag_.data() + static_cast<std::ptrdiff_t>(y + 1) * pw + 1;
    const std::int32_t* mag_above = mag - pw;
    const std::int32_t* mag_below = mag + pw;
    const std::int16_t* dx = dx_.data() + static_cast<std::ptrdiff_t>(y) * w;
    const std::int16_t* dy = dy_.data() + static_cast<std::ptrdiff_t>(y) * w;
    const int map_row = (y + 1) * pw + 1;
    std::uint8_t* map = map_.data() + map_row;
    for (int x = 0; x < w; ++x) {
      const int m = mag[x];
      bool local_max = false;
      if (m > low) {
        const int xs = dx[x], ys = dy[x];
        const int ax = std::abs(xs);
        const int ay = std::abs(ys) << kShift;
        const int tg22x = ax * kTan22;
        if (ay < tg22x) {
          local_max = m > mag[x - 1] && m >= mag[x + 1];
        } else {
          const int tg67x = tg22x + (ax << (kShift + 1));
          if (ay > tg67x) {
            local_max = m > mag_above[x] && m >= mag_below[x];
          } else {
            const int s = (xs ^ ys) < 0 ? -1 : 1;
            local_max = m > mag_above[x - s] && m > mag_below[x + s];
          }
        }
      }
      if (!local_max) {
        map[x] = 1;
      } else if (m > high) {
        map[x] = 2;
        stack_[static_cast<std::size_t>(top++)] = map_row + x;
      } else {
        map[x] = 0;
      }
    }
  }

  // Hysteresis: spread from every edge to its 8 neighbours that are candidates.
  const int offsets[8] = {-pw - 1, -pw, -pw + 1, -1, 1, pw - 1, pw, pw + 1};
  std::uint8_t* map = map_.data();
  while (top > 0) {
    const int at = stack_[static_cast<std::size_t>(--top)];
    for (const int offset : offsets) {
      const int next = at + offset;
      if (map[next] == 0) {
        map[next] = 2;
        stack_[static_cast<std::size_t>(top++)] = next;
      }
    }
  }

  for (int y = 0; y < h; ++y) {
    const std::uint8_t* in = map_.data() + static_cast<std::ptrdiff_t>(y + 1) * pw + 1;
    std::uint8_t* out = dst.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) out[x] = in[x] == 2 ? 255 : 0;
  }
}

}  // namespace kestrel::perception
