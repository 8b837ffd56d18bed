#pragma once
// Depth noise models applied to a rendered (clean) depth image, in place. Seeded; the
// same seed and images give the same noise. apply() does no allocation, locking or I/O
// (its row buffers are made in the constructor).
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
// Stereo's random bits per pixel are 32-bit hashes of (pixel index, a per-frame key drawn
// from the seeded generator): counter-based, so the pass is one vectorised loop per row.
// The "Gaussian" disparity noise is the sum of a hash's four bytes, scaled (Irwin-Hall
// of 4 uniforms: the normal's mean and sd, excess kurtosis -0.3, tails cut at 3.46 sigma)
// — a Box-Muller per pixel would cost more than the rendering, a table lookup does not
// vectorise.
#include <cstdint>
#include <string>
#include <vector>

#include "executive/base/random.hpp"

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
  Random rng_;
  std::vector<float> clean_rows_[2];  // clean rows above / at the one being written, padded
};

}  // namespace kestrel::camera
