#pragma once
// Depth noise models applied to a rendered (clean) depth image, in place. Seeded; the
// same seed and images give the same noise. apply() does no allocation, locking or I/O
// (scratch buffers and the normal table are made in the constructor).
//
//   none      the image is left as rendered.
//   stereo    like a stereo matcher (SGM): per pixel the disparity d = f b / z gets
//             Gaussian noise of disparity_sigma_px and is quantised to 1/subpixel_levels
//             px, then z = f b / d. So the depth error grows with z^2:
//             sigma_z ~= z^2 sigma_d / (f b). Missing returns (0): beyond max_range_m
//             (and where the noisy disparity falls below f b / max_range_m), and near
//             depth edges — a pixel whose horizontal (+-edge_window_px) or vertical (+-1)
//             neighbour differs by more than edge_threshold_rel * z (or is missing / sky)
//             is dropped with probability edge_dropout_prob (occlusion bands and
//             smeared borders of real stereo). Sky (+inf: nothing within range) stays +inf.
//   dropouts  every pixel independently missing (0) with probability `probability`.
//
// The Gaussian draws come from a 16384-entry table of exact normal quantiles indexed by
// random bits (2 ns per pixel instead of Box-Muller's ~40): tails beyond 3.9 sigma are cut.
#include <cstdint>
#include <string>
#include <vector>

#include "models/scene/random.hpp"

namespace kestrel::camera {

enum class NoiseModel { kNone, kStereo, kDropouts };

struct StereoNoise {
  double baseline_m = 0.1;
  double disparity_sigma_px = 0.1;
  int subpixel_levels = 16;
  double max_range_m = 20.0;
  int edge_window_px = 2;
  double edge_threshold_rel = 0.1;
  double edge_dropout_prob = 0.7;
};

struct NoiseOptions {
  NoiseModel model = NoiseModel::kNone;
  StereoNoise stereo;
  double dropout_probability = 0.02;
  double focal_px = 320.0;  // fx: the disparity's focal length
};

// "none" | "stereo" | "dropouts"; throws ConfigError otherwise.
NoiseModel parse_noise_model(const std::string& name);
const char* to_string(NoiseModel m);

class DepthNoise {
 public:
  DepthNoise(const NoiseOptions& options, int width_px, int height_px, std::uint64_t seed);
  void apply(float* depth);
  const NoiseOptions& options() const { return options_; }

 private:
  void apply_stereo(float* depth);
  void apply_dropouts(float* depth);
  NoiseOptions options_;
  int width_, height_;
  models::Random rng_;
  std::vector<float> clean_;   // copy of the rendered image (edge tests need it unchanged)
  std::vector<float> normal_;  // normal quantiles
  std::vector<float> row_padded_, row_noise_;  // per-row scratch (see apply_stereo)
  std::vector<std::uint8_t> row_drop_;
};

}  // namespace kestrel::camera
