#include "plugins/camera/depth_noise.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include "executive/base/error.hpp"

namespace kestrel::camera {
namespace {

// Standard deviation of the sum of four independent uniform bytes: sqrt(4 (256^2 - 1) / 12).
const double kByteSumSd = std::sqrt(4.0 * (256.0 * 256.0 - 1.0) / 12.0);

// Constants of one stereo pass, shared by every row.
struct StereoRowConstants {
  float fb, levels, inv_levels, max_range, min_disparity, edge_rel;
  float sigma_per_sum;           // disparity sigma / sd of the byte sum
  std::uint32_t edge_threshold;  // 16-bit: drop an edge pixel when the draw is below it
  int win;
};

// Rounds to the nearest integer (ties to even) for |x| < 2^22 without SSE4.1's roundps:
// adding 1.5 * 2^23 pushes the fraction out of the mantissa.
inline float round_magic(float x) {
  const float magic = 12582912.0f;
  return (x + magic) - magic;
}

// The random bits of a pixel: a 32-bit integer hash (Wellons' "lowbias32") of the pixel
// index mixed with a per-frame key. Counter-based, so the draws of a row are independent
// lanes and the loop vectorises (a sequential generator, one call per two pixels, was
// the pass's largest cost).
inline std::uint32_t pixel_bits(std::uint32_t index, std::uint32_t key) {
  std::uint32_t x = index * 0x9E3779B9u ^ key;
  x ^= x >> 16;
  x *= 0x7FEB352Du;
  x ^= x >> 15;
  x *= 0x846CA68Bu;
  x ^= x >> 16;
  return x;
}

// One row, branch-free per pixel (vectorisable). `padded` is the clean row with its
// border pixels repeated `win` times on both sides; up/down the clean neighbour rows.
// Sky (+inf) and missing (0) neighbours count as depth edges: |other - z| is large.
// Win < 0: the window from c.win (generic).
template <int Win>
[[gnu::always_inline]] inline void stereo_row(const float* padded, const float* up,
                                              const float* down, float* out, int W,
                                              std::uint32_t first_index, std::uint32_t key,
                                              const StereoRowConstants& c) {
  const int win = Win >= 0 ? Win : c.win;
  const float* row = padded + win;
  for (int u = 0; u < W; ++u) {
    const float z = row[u];
    float lo = std::min(up[u], down[u]), hi = std::max(up[u], down[u]);
    for (int k = 1; k <= win; ++k) {
      const float l = row[u - k], r = row[u + k];
      lo = std::min(lo, std::min(l, r));
      hi = std::max(hi, std::max(l, r));
    }
    // Every select below is between 32-bit values (no bools mixed in), which is what
    // lets GCC vectorise the loop.
    const float tolerance = c.edge_rel * z;
    // Random draws: the four bytes of one hash summed (Irwin-Hall of 4 uniforms: mean
    // 510, sd 147.8 -> a standard normal to within 0.3 excess kurtosis, tails cut at
    // 3.46 sigma) and 16 bits of a second hash for the edge dropout. Arithmetic only:
    // a table lookup would be a gather, which GCC does not vectorise here.
    const std::uint32_t index = first_index + static_cast<std::uint32_t>(u);
    const std::uint32_t bits = pixel_bits(index, key);
    const std::uint32_t byte_sum =
        (bits & 0xFFu) + ((bits >> 8) & 0xFFu) + ((bits >> 16) & 0xFFu) + (bits >> 24);
    const float noise_px =
        c.sigma_per_sum * (static_cast<float>(static_cast<int>(byte_sum)) - 510.0f);
    const std::uint32_t drop_draw = pixel_bits(index, key ^ 0x5BD1E995u) >> 16;
    // The neighbours' largest depth step, when this pixel's dropout draw says "drop".
    const float edge_step = drop_draw < c.edge_threshold ? std::max(hi - z, z - lo) : -1.0f;
    const float d = c.fb / z + noise_px;
    const float dq = round_magic(d * c.levels) * c.inv_levels;
    float noisy = c.fb / dq;
    noisy = dq <= c.min_disparity ? 0.0f : noisy;
    noisy = z > c.max_range ? 0.0f : noisy;
    noisy = edge_step > tolerance ? 0.0f : noisy;  // a dropped depth-edge pixel
    // Missing (0, or NaN) stays missing and sky (+inf) stays sky: only finite z > 0 change.
    float result = z < std::numeric_limits<float>::infinity() ? noisy : z;
    result = z > 0.0f ? result : z;
    out[u] = result;
  }
}

// The per-row kernel, compiled twice: for the baseline x86-64 the project builds for
// (SSE2: no 32-bit integer multiply, no gather, so the hash runs lane by lane) and for
// AVX2 (8 lanes; picked at run time when the CPU has it). No FMA: contracting
// d * levels + magic would change the rounding, and the bytes must not depend on the
// CPU. Both give the same bytes (IEEE single precision, same operations).
using StereoRowFn = void (*)(const float*, const float*, const float*, float*, int, std::uint32_t,
                             std::uint32_t, const StereoRowConstants&);

template <int Win>
void stereo_row_baseline(const float* padded, const float* up, const float* down, float* out, int W,
                         std::uint32_t first, std::uint32_t key, const StereoRowConstants& c) {
  stereo_row<Win>(padded, up, down, out, W, first, key, c);
}

#if defined(__x86_64__) && defined(__GNUC__)
template <int Win>
[[gnu::target("avx2")]] void stereo_row_avx2(const float* padded, const float* up,
                                             const float* down, float* out, int W,
                                             std::uint32_t first, std::uint32_t key,
                                             const StereoRowConstants& c) {
  stereo_row<Win>(padded, up, down, out, W, first, key, c);
}
#endif

template <int Win>
StereoRowFn pick_stereo_row() {
#if defined(__x86_64__) && defined(__GNUC__)
  if (__builtin_cpu_supports("avx2")) return &stereo_row_avx2<Win>;
#endif
  return &stereo_row_baseline<Win>;
}

// The window as a constant lets the compiler unroll and vectorise; other windows run the
// generic kernel.
StereoRowFn stereo_row_for(int win) {
  switch (win) {
    case 0: return pick_stereo_row<0>();
    case 1: return pick_stereo_row<1>();
    case 2: return pick_stereo_row<2>();
    case 3: return pick_stereo_row<3>();
    default: return pick_stereo_row<-1>();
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
  if (options.model == NoiseModel::kStereo) {
    const int win = std::max(0, options.stereo.edge_window_px);
    for (auto& r : clean_rows_) r.resize(static_cast<std::size_t>(width_px + 2 * win));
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
  const auto threshold =
      static_cast<std::uint64_t>(std::llround(options_.dropout_probability * 65536.0));
  for (std::size_t i = 0; i < n; i += 4) {
    std::uint64_t bits = rng_.next_u64();  // four 16-bit draws
    for (std::size_t j = i; j < std::min(n, i + 4); ++j, bits >>= 16)
      if ((bits & 0xFFFF) < threshold) depth[j] = 0.0f;
  }
}

void DepthNoise::apply_stereo(float* depth) {
  const StereoNoise& s = options_.stereo;
  const auto fb = static_cast<float>(options_.focal_px * s.baseline_m);  // px * m
  const auto levels = static_cast<float>(s.subpixel_levels);
  const auto max_range = static_cast<float>(s.max_range_m);
  const int win = s.edge_window_px;
  const StereoRowConstants c{
      fb,
      levels,
      1.0f / levels,
      max_range,
      fb / max_range,
      static_cast<float>(s.edge_threshold_rel),
      static_cast<float>(s.disparity_sigma_px / kByteSumSd),
      static_cast<std::uint32_t>(std::llround(s.edge_dropout_prob * 65536.0)),
      win};
  const auto key = static_cast<std::uint32_t>(rng_.next_u64() >> 32);  // this frame's draws
  const StereoRowFn row_kernel = stereo_row_for(win);
  const int W = width_;
  // The image is overwritten row by row, so the clean rows the edge test needs are kept
  // in three padded row buffers: the row above, this row, and (read from the image, still
  // clean) the row below. No copy of the whole image.
  auto load = [&](float* padded, int v) {
    const float* src = depth + static_cast<std::size_t>(v) * static_cast<std::size_t>(W);
    std::memcpy(padded + win, src, static_cast<std::size_t>(W) * sizeof(float));
    for (int k = 0; k < win; ++k) {
      padded[k] = src[0];
      padded[win + W + k] = src[W - 1];
    }
  };
  float* above = clean_rows_[0].data();
  float* current = clean_rows_[1].data();
  for (int v = 0; v < height_; ++v) {
    load(current, v);
    float* out = depth + static_cast<std::size_t>(v) * static_cast<std::size_t>(W);
    const float* up = v > 0 ? above + win : current + win;  // the image border is no edge
    const float* down = v + 1 < height_ ? out + W : current + win;
    const auto first = static_cast<std::uint32_t>(v) * static_cast<std::uint32_t>(W);
    row_kernel(current, up, down, out, W, first, key, c);
    std::swap(above, current);
  }
}

}  // namespace kestrel::camera
