#include "plugins/camera/depth_noise.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "executive/error.hpp"

namespace kestrel::camera {
namespace {

constexpr int kNormalBits = 14;
constexpr std::uint32_t kNormalMask = (1u << kNormalBits) - 1;

// Standard normal quantile by bisection on erfc (configure time only).
double normal_quantile(double p) {
  double lo = -10, hi = 10;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// Constants of one stereo pass, shared by every row.
struct StereoRowConstants {
  float fb, levels, inv_levels, max_range, min_disparity, edge_rel;
  int win;
  const float* noise_px;           // sigma * N(0, 1) per pixel of the row
  const std::uint8_t* edge_drop;   // 1: drop the pixel if it is on a depth edge
};

// Rounds to the nearest integer (ties to even) for |x| < 2^22 without SSE4.1's roundps:
// adding 1.5 * 2^23 pushes the fraction out of the mantissa.
inline float round_magic(float x) {
  const float magic = 12582912.0f;
  return (x + magic) - magic;
}

// One row, branch-free per pixel (vectorisable). Sky (+inf) and missing (0) neighbours
// count as depth edges: |other - z| is large. Win < 0: the window from c.win (generic).
template <int Win>
void stereo_row(const float* row, const float* up, const float* down, const float* padded, float* out, int W,
                const StereoRowConstants& c) {
  const int win = Win >= 0 ? Win : c.win;
  for (int u = 0; u < W; ++u) {
    const float z = row[u];
    float lo = std::min(up[u], down[u]), hi = std::max(up[u], down[u]);
    for (int k = 1; k <= win; ++k) {
      const float l = padded[win + u - k], r = padded[win + u + k];
      lo = std::min(lo, std::min(l, r));
      hi = std::max(hi, std::max(l, r));
    }
    const float tolerance = c.edge_rel * z;
    const bool edge = (hi - z > tolerance) | (z - lo > tolerance);
    const float d = c.fb / z + c.noise_px[u];
    const float dq = round_magic(d * c.levels) * c.inv_levels;
    float noisy = c.fb / dq;
    noisy = (dq <= c.min_disparity) | (z > c.max_range) | (edge & (c.edge_drop[u] != 0)) ? 0.0f : noisy;
    // Missing (0, or NaN) stays missing and sky (+inf) stays sky: only finite z > 0 change.
    const bool measurable = (z > 0.0f) & (z < std::numeric_limits<float>::infinity());
    out[u] = measurable ? noisy : z;
  }
}

}  // namespace

NoiseModel parse_noise_model(const std::string& name) {
  if (name == "none") return NoiseModel::kNone;
  if (name == "stereo") return NoiseModel::kStereo;
  if (name == "dropouts") return NoiseModel::kDropouts;
  throw ConfigError("noise must be \"none\", \"stereo\" or \"dropouts\" (got \"" + name + "\")");
}

const char* to_string(NoiseModel m) {
  switch (m) {
    case NoiseModel::kNone: return "none";
    case NoiseModel::kStereo: return "stereo";
    case NoiseModel::kDropouts: return "dropouts";
  }
  return "?";
}

DepthNoise::DepthNoise(const NoiseOptions& options, int width_px, int height_px, std::uint64_t seed)
    : options_(options), width_(width_px), height_(height_px), rng_(seed) {
  const std::size_t n = static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px);
  if (options.model == NoiseModel::kStereo) {
    clean_.resize(n);
    const int win = std::max(0, options.stereo.edge_window_px);
    row_padded_.resize(static_cast<std::size_t>(width_px + 2 * win));
    row_noise_.resize(static_cast<std::size_t>(width_px));
    row_drop_.resize(static_cast<std::size_t>(width_px));
    normal_.resize(std::size_t{1} << kNormalBits);
    for (std::size_t i = 0; i < normal_.size(); ++i)
      normal_[i] = static_cast<float>(normal_quantile((static_cast<double>(i) + 0.5) / static_cast<double>(normal_.size())));
  }
}

void DepthNoise::apply(float* depth) {
  switch (options_.model) {
    case NoiseModel::kNone: return;
    case NoiseModel::kStereo: apply_stereo(depth); return;
    case NoiseModel::kDropouts: apply_dropouts(depth); return;
  }
}

void DepthNoise::apply_dropouts(float* depth) {
  const std::size_t n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  const auto threshold = static_cast<std::uint64_t>(std::llround(options_.dropout_probability * 65536.0));
  for (std::size_t i = 0; i < n; i += 4) {
    std::uint64_t bits = rng_.next_u64();  // four 16-bit draws
    for (std::size_t j = i; j < std::min(n, i + 4); ++j, bits >>= 16)
      if ((bits & 0xFFFF) < threshold) depth[j] = 0.0f;
  }
}

void DepthNoise::apply_stereo(float* depth) {
  const StereoNoise& s = options_.stereo;
  const std::size_t n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  std::memcpy(clean_.data(), depth, n * sizeof(float));
  const auto fb = static_cast<float>(options_.focal_px * s.baseline_m);  // px * m
  const auto sigma = static_cast<float>(s.disparity_sigma_px);
  const auto levels = static_cast<float>(s.subpixel_levels);
  const auto inv_levels = 1.0f / levels;
  const auto max_range = static_cast<float>(s.max_range_m);
  const float min_disparity = fb / max_range;
  const auto edge_rel = static_cast<float>(s.edge_threshold_rel);
  const auto edge_threshold = static_cast<std::uint32_t>(std::llround(s.edge_dropout_prob * 65536.0));
  const int win = s.edge_window_px;
  const int W = width_;
  const StereoRowConstants c{fb, levels, inv_levels, max_range, min_disparity, edge_rel, win, row_noise_.data(),
                             row_drop_.data()};
  float* padded = row_padded_.data();       // the row with its border pixels repeated
  float* noise_px = row_noise_.data();      // sigma * N(0, 1) per pixel
  std::uint8_t* edge_drop = row_drop_.data();  // 1: drop this pixel if it is on an edge
  for (int v = 0; v < height_; ++v) {
    const float* row = clean_.data() + static_cast<std::size_t>(v) * static_cast<std::size_t>(W);
    const float* up = v > 0 ? row - W : row;  // the image border is no edge
    const float* down = v + 1 < height_ ? row + W : row;
    float* out = depth + static_cast<std::size_t>(v) * static_cast<std::size_t>(W);
    for (int k = 0; k < win; ++k) {
      padded[k] = row[0];
      padded[win + W + k] = row[W - 1];
    }
    std::memcpy(padded + win, row, static_cast<std::size_t>(W) * sizeof(float));
    // Random draws: 32 bits per pixel (14 for the normal table, 16 for the edge dropout).
    for (int u = 0; u < W; u += 2) {
      const std::uint64_t bits = rng_.next_u64();
      for (int h = 0; h < 2 && u + h < W; ++h) {
        const auto r = static_cast<std::uint32_t>(bits >> (32 * h));
        noise_px[u + h] = sigma * normal_[r & kNormalMask];
        edge_drop[u + h] = ((r >> kNormalBits) & 0xFFFFu) < edge_threshold;
      }
    }
    switch (win) {  // the window as a constant lets the compiler unroll and vectorise
      case 0: stereo_row<0>(row, up, down, padded, out, W, c); break;
      case 1: stereo_row<1>(row, up, down, padded, out, W, c); break;
      case 2: stereo_row<2>(row, up, down, padded, out, W, c); break;
      case 3: stereo_row<3>(row, up, down, padded, out, W, c); break;
      default: stereo_row<-1>(row, up, down, padded, out, W, c); break;
    }
  }
}

}  // namespace kestrel::camera
