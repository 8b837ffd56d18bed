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
  const auto max_range = static_cast<float>(s.max_range_m);
  const float min_disparity = fb / max_range;
  const auto edge_rel = static_cast<float>(s.edge_threshold_rel);
  const auto edge_threshold = static_cast<std::uint64_t>(std::llround(s.edge_dropout_prob * 65536.0));
  const int win = s.edge_window_px;
  const float* c = clean_.data();
  auto differs = [edge_rel](float z, float other) {
    // Sky (+inf) and missing (0) neighbours count as an edge: |other - z| is large.
    return std::abs(other - z) > edge_rel * z;
  };
  for (int v = 0; v < height_; ++v) {
    for (int u = 0; u < width_; ++u) {
      const std::size_t at = static_cast<std::size_t>(v) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(u);
      const float z = c[at];
      if (!(z > 0.0f) || std::isinf(z)) continue;  // missing stays missing, sky stays sky
      const std::uint64_t bits = rng_.next_u64();
      if (z > max_range) {
        depth[at] = 0.0f;
        continue;
      }
      bool edge = false;
      for (int k = 1; k <= win && !edge; ++k) {
        if (u - k >= 0) edge = differs(z, c[at - static_cast<std::size_t>(k)]);
        if (!edge && u + k < width_) edge = differs(z, c[at + static_cast<std::size_t>(k)]);
      }
      if (!edge && v > 0) edge = differs(z, c[at - static_cast<std::size_t>(width_)]);
      if (!edge && v + 1 < height_) edge = differs(z, c[at + static_cast<std::size_t>(width_)]);
      if (edge && ((bits >> 16) & 0xFFFF) < edge_threshold) {
        depth[at] = 0.0f;
        continue;
      }
      const float d = fb / z + sigma * normal_[bits & kNormalMask];
      const float dq = std::nearbyint(d * levels) / levels;
      depth[at] = dq <= min_disparity ? 0.0f : fb / dq;
    }
  }
}

}  // namespace kestrel::camera
