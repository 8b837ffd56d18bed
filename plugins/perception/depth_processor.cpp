#include "plugins/perception/depth_processor.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>

extern const char kestrel_perception_yaml[];

namespace kestrel::perception {
namespace {

constexpr const char* kDefaultsSource = "plugins/perception/perception.yaml";
constexpr int kPrefetchRows = 20;

int get_int_at_least(const Params& p, const std::string& key, int lo) {
  const auto v = p.get_int(key);
  if (v < lo) p.fail(key, "must be >= " + std::to_string(lo) + " (got " + std::to_string(v) + ")");
  // Narrowed to int below: refuse what does not fit (1e6 is far above any image size).
  if (v > 1'000'000) p.fail(key, "must be <= 1000000 (got " + std::to_string(v) + ")");
  return static_cast<int>(v);
}

// One image row (row y) folded into the column-wise nearest of its band and the row it
// was first seen in: the hot loop (307 200 pixels a frame), a subtraction, an unsigned
// compare and two selects per pixel, branch-free in the pixel's own width so that it
// vectorises (16 u16 or 8 f32 lanes per AVX2 instruction); built twice, for AVX2 and the
// baseline (SSE2), the AVX2 one chosen at the first call when the CPU has it. (Not GCC's
// target_clones: its IFUNC resolver runs during relocation, before a sanitizer runtime is
// up, and a ThreadSanitizer build of the program crashed there before main.)
// Keys: the pixel minus the smallest valid value, as an unsigned number of the pixel's
// width (an f32 pixel as its bit pattern: for non-negative floats the integer order is the
// float order). The shift keeps the order of valid depths and wraps everything below
// depth_min (0, negatives, too near) to the top, so the keys rank
//   valid [0, valid_max] < beyond depth_max (seen free space) (valid_max, far_max]
//   < nothing seen (65535, NaN, below depth_min, negative)
// and a cell's smallest key tells all (see classify).
template <typename Key>
[[gnu::always_inline]] inline void band_row_loop(Key lo, const Key* __restrict row, int width,
                                                 Key* __restrict column_min, Key y,
                                                 Key* __restrict column_row) {
  for (int x = 0; x < width; ++x) {
    const auto key = static_cast<Key>(row[x] - lo);
    const bool nearer = key < column_min[x];
    column_min[x] = nearer ? key : column_min[x];
    column_row[x] = nearer ? y : column_row[x];
  }
}
template <typename Key>
void band_row_baseline(Key lo, const Key* row, int width, Key* column_min, Key y, Key* column_row) {
  band_row_loop(lo, row, width, column_min, y, column_row);
}
template <typename Key>
[[gnu::target("avx2")]] void band_row_avx2(Key lo, const Key* row, int width, Key* column_min,
                                           Key y, Key* column_row) {
  band_row_loop(lo, row, width, column_min, y, column_row);
}
template <typename Key>
using BandRowFn = void (*)(Key, const Key*, int, Key*, Key, Key*);
template <typename Key>
BandRowFn<Key> pick_band_row() {
#if defined(__x86_64__) && defined(__GNUC__)
  if (__builtin_cpu_supports("avx2")) return &band_row_avx2<Key>;
#endif
  return &band_row_baseline<Key>;
}

template <typename Unsigned>
struct Band {
  using Pixel = Unsigned;
  using Key = Unsigned;
  static constexpr Key kUnset = std::numeric_limits<Key>::max();  // ranks as nothing seen
  Key lo;                                                         // the smallest valid pixel value
  std::int64_t valid_max;  // largest valid key (negative: none is valid)
  std::int64_t far_max;    // largest "beyond depth_max" key (65534 or +inf's bits, minus lo)

  enum class Kind { kValid, kFar, kUnseen };
  Kind classify(Key key) const {
    const auto k = static_cast<std::int64_t>(key);
    return k <= valid_max ? Kind::kValid : (k <= far_max ? Kind::kFar : Kind::kUnseen);
  }
  Pixel pixel_of(Key key) const { return static_cast<Pixel>(key + lo); }
  void band_row(const Pixel* row, int width, Key* column_min, Key y, Key* column_row) const {
    static const auto kernel = pick_band_row<Unsigned>();
    kernel(lo, row, width, column_min, y, column_row);
  }
};
using U16Band = Band<std::uint16_t>;
using F32Band = Band<std::uint32_t>;

}  // namespace

const char* to_string(FrameError error) {
  switch (error) {
    case FrameError::kNone: return "none";
    case FrameError::kNoImage: return "depth frame without an image";
    case FrameError::kBadIntrinsics:
      return "depth frame intrinsics are not finite, fx/fy not > 0, or the size is below the "
             "downsampled grid or above max_image_width_px";
    case FrameError::kBadMount:
      return "depth frame camera mount is not finite or its rotation is not a rotation";
    case FrameError::kWrongSize:
      return "depth image size differs from its frame's intrinsics (width_px x height_px)";
    case FrameError::kWrongEncoding: return "depth image encoding is neither u16 nor f32";
    case FrameError::kShortBuffer:
      return "depth image holds fewer bytes than width x height pixels";
    case FrameError::kBadScale: return "u16 depth image scale_m is not a finite number > 0";
    case FrameError::kBadPose:
      return "depth frame pose is not finite or its quaternion is not unit";
    case FrameError::kCount: break;
  }
  return "unknown";
}

// ---- configuration ----------------------------------------------------------------------

Eigen::Isometry3d body_from_camera(const msg::CameraMount& mount) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = mount.rotation_body_from_camera;
  t.translation() = mount.translation_body_from_camera_m;
  return t;
}

Params PerceptionConfig::default_params() {
  return Params::from_text(kestrel_perception_yaml, kDefaultsSource);
}

PerceptionConfig PerceptionConfig::from_params(const Params& p) {
  PerceptionConfig c;
  c.max_image_width_px = get_int_at_least(p, "max_image_width_px", 1);
  c.depth_min_m = p.get_positive("depth_min_m");
  c.depth_max_m = p.get_positive("depth_max_m");
  if (c.depth_max_m <= c.depth_min_m) p.fail("depth_max_m", "must be > depth_min_m");
  c.ds_width_px = get_int_at_least(p, "downsample_width_px", 1);
  c.ds_height_px = get_int_at_least(p, "downsample_height_px", 1);
  if (c.ds_width_px > c.max_image_width_px)
    p.fail("downsample_width_px", "must be <= max_image_width_px");
  c.safe_distance_m = p.get_positive("safe_distance_m");
  c.speed_mps = p.get_positive("speed_mps");
  c.mpc_dt_s = p.get_positive("mpc_dt_s");
  c.dilation_kernel_max_px = get_int_at_least(p, "dilation_kernel_max_px", 1);
  c.canny_low = p.get_in_range("canny_low", 0, 1e6);
  c.canny_high = p.get_in_range("canny_high", c.canny_low, 1e6);
  c.edge_min_step_m = p.get_positive("edge_min_step_m");
  c.blind_center_fraction = p.get_in_range("blind_center_fraction", 0.01, 1.0);
  c.blind_unseen_fraction = p.get_in_range("blind_unseen_fraction", 0.0, 1.0);
  c.keyframes.enabled = p.get_bool("keyframes_enabled");
  c.keyframes.th_dist_m = p.get_positive("keyframe_th_dist_m");
  c.keyframes.th_count = get_int_at_least(p, "keyframe_th_count", 1);
  c.keyframes.max_keyframes = get_int_at_least(p, "max_keyframes", 0);
  c.kd_tree_leaf_size = get_int_at_least(p, "kd_tree_leaf_size", 1);
  c.map_pool_size = get_int_at_least(p, "map_pool_size", 2);
  return c;
}

int PerceptionConfig::dilation_kernel_unclamped_px(const msg::CameraIntrinsics& camera) const {
  const double half = 0.5 * safe_distance_m / (speed_mps * mpc_dt_s) * downsampled_focal_px(camera);
  return 2 * static_cast<int>(std::floor(std::min(half, 1e6))) + 1;
}

int PerceptionConfig::dilation_kernel_px(const msg::CameraIntrinsics& camera) const {
  int r = std::clamp(dilation_kernel_unclamped_px(camera), 1, dilation_kernel_max_px);
  if (r % 2 == 0) --r;  // keep it odd (centred) when the clamp is even
  return r;
}

// ---- processor ----------------------------------------------------------------------------

namespace {

// Sets every element of a continuous Mat of T: cv::Mat::setTo allocates a scratch buffer
// on every call, this does not.
template <typename T>
void fill(cv::Mat& m, T value) {
  std::fill(m.ptr<T>(0), m.ptr<T>(0) + m.total(), value);
}

// dst[j] = min(a[j], a[j + offset]) for j < count (a and dst distinct: it vectorises).
void min_of_pairs(const float* __restrict a, std::size_t offset, std::size_t count,
                  float* __restrict dst) {
  for (std::size_t j = 0; j < count; ++j) dst[j] = std::min(a[j], a[j + offset]);
}

// out[i * lanes + l] = min over d < k of in[(i + d) * lanes + l], for i < n_out and every
// lane l: a sliding minimum along one axis of (n_out + k - 1) elements of `lanes` floats
// each, by doubling. tmp_a and tmp_b hold (n_out + k - 1) * lanes floats each; in, out and
// both distinct.
void sliding_min(const float* in, int n_out, int k, int lanes, float* tmp_a, float* tmp_b,
                 float* out) {
  const auto n_in = static_cast<std::size_t>(n_out + k - 1);
  const auto stride = static_cast<std::size_t>(lanes);
  const float* current = in;  // current[i]: the minimum over `width` elements from i
  float* next = tmp_a;
  std::size_t width = 1;
  while (2 * width <= static_cast<std::size_t>(k)) {
    min_of_pairs(current, width * stride, (n_in - 2 * width + 1) * stride, next);
    current = next;
    next = next == tmp_a ? tmp_b : tmp_a;
    width *= 2;
  }
  // [i, i + width) and [i + k - width, i + k) overlap (2 width > k) and cover the window.
  min_of_pairs(current, (static_cast<std::size_t>(k) - width) * stride,
               static_cast<std::size_t>(n_out) * stride, out);
}

}  // namespace

SquareMinFilter::SquareMinFilter(int max_width, int max_height, int max_k)
    : max_width_(max_width), max_height_(max_height), max_k_(max_k) {
  const auto w = static_cast<std::size_t>(max_width), h = static_cast<std::size_t>(max_height);
  const auto pad = static_cast<std::size_t>(std::max(max_k, 1) - 1);
  const std::size_t padded = std::max(w + pad, (h + pad) * w);  // a padded row or column stack
  pad_.resize(padded);
  tmp_a_.resize(padded);
  tmp_b_.resize(padded);
  rows_.resize(w * h);
}

void SquareMinFilter::apply(const cv::Mat& src, int k, cv::Mat& dst) {
  const int w = src.cols, h = src.rows, half = k / 2;
  if (w > max_width_ || h > max_height_ || k > max_k_ || k < 1 || !dst.isContinuous() ||
      dst.size() != src.size())
    throw std::invalid_argument(
        "SquareMinFilter: image or kernel larger than configured, or dst not src-sized");
  // Rows: each padded with copies of its end pixels, then its sliding minimum.
  for (int y = 0; y < h; ++y) {
    const float* in = src.ptr<float>(y);
    for (int i = 0; i < half; ++i) {
      pad_[static_cast<std::size_t>(i)] = in[0];
      pad_[static_cast<std::size_t>(half + w + i)] = in[w - 1];
    }
    std::copy(in, in + w, pad_.begin() + half);
    sliding_min(pad_.data(), w, k, 1, tmp_a_.data(), tmp_b_.data(),
                rows_.data() + static_cast<std::size_t>(y) * w);
  }
  // Columns: the row results stacked with copies of the first and last row, then the
  // sliding minimum over rows (all columns side by side).
  const auto row_floats = static_cast<std::size_t>(w);
  for (int r = -half; r < h + half; ++r) {
    const float* row =
        rows_.data() + static_cast<std::size_t>(std::clamp(r, 0, h - 1)) * row_floats;
    std::copy(row, row + w,
              pad_.begin() +
                  static_cast<std::ptrdiff_t>(static_cast<std::size_t>(r + half) * row_floats));
  }
  sliding_min(pad_.data(), h, k, w, tmp_a_.data(), tmp_b_.data(), dst.ptr<float>(0));
}

DepthProcessor::DepthProcessor(const PerceptionConfig& config)
    : config_(config),
      canny_detector_(config.ds_width_px, config.ds_height_px),
      min_filter_(config.ds_width_px, config.ds_height_px,
                  std::max(config.dilation_kernel_max_px, 3)) {
  const int w = config_.ds_width_px, h = config_.ds_height_px;
  far_m_ = static_cast<float>(4.0 * config_.depth_max_m + 100.0);
  cell_x_begin_.assign(static_cast<std::size_t>(w) + 1, 0);
  cell_y_begin_.assign(static_cast<std::size_t>(h) + 1, 0);
  const auto width = static_cast<std::size_t>(config_.max_image_width_px);
  column_min_u16_.resize(width);
  column_min_u32_.resize(width);
  column_row_u16_.resize(width);
  column_row_u32_.resize(width);
  const auto cells = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  cell_u_.assign(cells, -1);
  cell_v_.assign(cells, -1);
  cell_far_.assign(cells, 0);
  cell_key_.assign(cells, 0);
  depth_ds_.create(h, w, CV_32F);
  dilated_.create(h, w, CV_32F);
  near3_.create(h, w, CV_32F);
  gray_.create(h, w, CV_8U);
  canny_.create(h, w, CV_8U);
  edge_mask_.create(h, w, CV_8U);
  obstacle_points_.resize(cells);
  edge_points_.resize(cells);
  fail(FrameError::kNone);  // a valid empty (blind) result until the first frame
}

FrameError DepthProcessor::check_camera(const msg::CameraIntrinsics& camera,
                                        const msg::CameraMount& mount) const {
  const bool finite = std::isfinite(camera.fx_px) && std::isfinite(camera.fy_px) &&
                      std::isfinite(camera.cx_px) && std::isfinite(camera.cy_px);
  if (!finite || !(camera.fx_px > 0) || !(camera.fy_px > 0) ||
      camera.width_px < config_.ds_width_px || camera.height_px < config_.ds_height_px ||
      camera.width_px > config_.max_image_width_px)
    return FrameError::kBadIntrinsics;
  const Eigen::Matrix3d& r = mount.rotation_body_from_camera;
  if (!r.allFinite() || !mount.translation_body_from_camera_m.allFinite() ||
      !(r.transpose() * r).isIdentity(1e-6) || !(std::abs(r.determinant() - 1.0) <= 1e-6))
    return FrameError::kBadMount;
  return FrameError::kNone;
}

// The cells' pixel bounds for the frame's size (recomputed in place when it changes) and
// the dilation kernel for its focal length.
void DepthProcessor::use_camera(const msg::CameraIntrinsics& camera) {
  if (camera.width_px != camera_.width_px || camera.height_px != camera_.height_px) {
    const int w = config_.ds_width_px, h = config_.ds_height_px;
    for (int i = 0; i <= w; ++i)
      cell_x_begin_[static_cast<std::size_t>(i)] = i * camera.width_px / w;
    for (int j = 0; j <= h; ++j)
      cell_y_begin_[static_cast<std::size_t>(j)] = j * camera.height_px / h;
  }
  camera_ = camera;
  kernel_px_ = config_.dilation_kernel_px(camera);
}

Eigen::Vector2i DepthProcessor::kept_pixel(int cell_x, int cell_y) const {
  const auto cell = static_cast<std::size_t>(cell_y * config_.ds_width_px + cell_x);
  return Eigen::Vector2i(cell_u_[cell], cell_v_[cell]);
}

void DepthProcessor::fail(FrameError error) {
  error_ = error;
  blind_ = true;
  obstacle_count_ = 0;
  edge_count_ = 0;
  std::fill(cell_u_.begin(), cell_u_.end(), -1);
  std::fill(cell_v_.begin(), cell_v_.end(), -1);
  fill<float>(depth_ds_, far_m_);
  fill<float>(dilated_, far_m_);
  fill<std::uint8_t>(gray_, 255);
  fill<std::uint8_t>(canny_, 0);
  fill<std::uint8_t>(edge_mask_, 0);
}

// Pass 1 (vectorised, band_row above): per band of rows forming one cell row, the
// column-wise smallest key and the first row holding it. Pass 2 (short): per cell, the
// smallest over its columns; the cell keeps that pixel — the first column, then that
// column's first row holding the key (what a strict `<` scan in either order finds) —, or
// records "far" / "nothing seen". (Searching the column for the row afterwards cost a
// mispredicted loop exit per cell: ~20 us a TUM frame more than tracking it in pass 1.)
template <typename Pixel, typename BandT>
void DepthProcessor::downsample(const Pixel* pixels, BandT band, double metres_per_unit) {
  using Key = typename BandT::Key;
  const int width = camera_.width_px;
  const int w = config_.ds_width_px;
  Key *column_min, *column_row;
  if constexpr (sizeof(Key) == 2) {
    column_min = column_min_u16_.data();
    column_row = column_row_u16_.data();
  } else {
    column_min = column_min_u32_.data();
    column_row = column_row_u32_.data();
  }
  for (int cy = 0; cy < config_.ds_height_px; ++cy) {
    const int y_begin = cell_y_begin_[static_cast<std::size_t>(cy)];
    const int y_end = cell_y_begin_[static_cast<std::size_t>(cy) + 1];
    std::fill(column_min, column_min + width, BandT::kUnset);
    for (int y = y_begin; y < y_end; ++y) {
      const Pixel* row = pixels + static_cast<std::ptrdiff_t>(y) * width;
      if (y + kPrefetchRows < camera_.height_px) {
        const char* ahead =
            reinterpret_cast<const char*>(row + static_cast<std::ptrdiff_t>(kPrefetchRows) * width);
        for (std::size_t b = 0; b < width * sizeof(Pixel); b += 64) __builtin_prefetch(ahead + b);
      }
      band.band_row(row, width, column_min, static_cast<Key>(y), column_row);
    }
    for (int cx = 0; cx < w; ++cx) {
      // The first column with the smallest key (what a strict `<` scan from the left
      // finds), as one unsigned minimum over (key, column) pairs packed into 64 bits; two
      // interleaved minima halve the chain of dependent compares that made this short
      // loop cost as much as a quarter of the image pass.
      const int x_end = cell_x_begin_[static_cast<std::size_t>(cx) + 1];
      auto packed = [&](int x) {
        return (static_cast<std::uint64_t>(column_min[x]) << 32) | static_cast<std::uint32_t>(x);
      };
      std::uint64_t even = std::numeric_limits<std::uint64_t>::max(), odd = even;
      int x = cell_x_begin_[static_cast<std::size_t>(cx)];
      for (; x + 1 < x_end; x += 2) {
        even = std::min(even, packed(x));
        odd = std::min(odd, packed(x + 1));
      }
      if (x < x_end) even = std::min(even, packed(x));
      const std::uint64_t nearest = std::min(even, odd);
      const auto best = static_cast<Key>(nearest >> 32);
      const auto best_x = static_cast<int>(nearest & 0xffffffffu);
      const std::size_t cell = static_cast<std::size_t>(cy * w + cx);
      const auto kind = band.classify(best);
      cell_far_[cell] = kind == BandT::Kind::kFar;
      if (kind == BandT::Kind::kValid) {
        const Pixel value = band.pixel_of(best);
        cell_u_[cell] = best_x;
        cell_v_[cell] = static_cast<int>(column_row[best_x]);
        cell_key_[cell] = static_cast<std::int32_t>(value);
        if constexpr (sizeof(Key) == 4) {
          float metres;
          std::memcpy(&metres, &value, sizeof metres);
          depth_ds_.at<float>(cy, cx) = metres;
        } else {
          depth_ds_.at<float>(cy, cx) = static_cast<float>(value * metres_per_unit);
        }
      } else {
        cell_u_[cell] = -1;
        cell_v_[cell] = -1;
        depth_ds_.at<float>(cy, cx) = far_m_;
      }
    }
  }
}

FrameError DepthProcessor::process(const msg::DepthImage& image,
                                   const msg::CameraIntrinsics& camera,
                                   const msg::CameraMount& mount,
                                   const Eigen::Vector3d& body_position_m,
                                   const Eigen::Quaterniond& body_orientation) {
  if (const FrameError camera_error = check_camera(camera, mount);
      camera_error != FrameError::kNone) {
    fail(camera_error);
    return error_;
  }
  if (image.width != camera.width_px || image.height != camera.height_px) {
    fail(FrameError::kWrongSize);
    return error_;
  }
  if (image.encoding != msg::DepthEncoding::kU16 && image.encoding != msg::DepthEncoding::kF32) {
    fail(FrameError::kWrongEncoding);
    return error_;
  }
  const bool is_u16 = image.encoding == msg::DepthEncoding::kU16;
  const std::size_t pixels =
      static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height);
  if (image.bytes.size() < pixels * (is_u16 ? 2u : 4u)) {
    fail(FrameError::kShortBuffer);
    return error_;
  }
  if (is_u16 && !(std::isfinite(image.scale_m) && image.scale_m > 0)) {
    fail(FrameError::kBadScale);
    return error_;
  }
  if (!body_position_m.allFinite() || !body_orientation.coeffs().allFinite() ||
      std::abs(body_orientation.norm() - 1.0) > 1e-3) {
    fail(FrameError::kBadPose);
    return error_;
  }
  error_ = FrameError::kNone;
  use_camera(camera);

  Eigen::Isometry3d world_from_body = Eigen::Isometry3d::Identity();
  world_from_body.linear() = body_orientation.normalized().toRotationMatrix();
  world_from_body.translation() = body_position_m;
  world_from_camera_ = world_from_body * body_from_camera(mount);
  body_position_m_ = body_position_m;
  body_forward_ = world_from_body.linear().col(0);
  fov_ = models::FieldOfView::from_camera(
      world_from_camera_, camera_.fx_px, camera_.fy_px, camera_.cx_px, camera_.cy_px,
      camera_.width_px, camera_.height_px, config_.depth_min_m, config_.depth_max_m);

  double metres_per_unit = 1.0;
  if (is_u16) {
    metres_per_unit = image.scale_m;
    // Valid raw values: [ceil(min / scale), floor(max / scale)], never 0 or 65535.
    const double lo = std::max(1.0, std::ceil(config_.depth_min_m / metres_per_unit));
    const double hi = std::min(65534.0, std::floor(config_.depth_max_m / metres_per_unit));
    const auto raw_lo = static_cast<std::int64_t>(std::min(lo, 65535.0));
    const auto raw_hi = static_cast<std::int64_t>(std::max(hi, 0.0));
    downsample(image.u16(),
               U16Band{static_cast<std::uint16_t>(raw_lo), raw_hi - raw_lo, 65534 - raw_lo},
               metres_per_unit);
  } else {
    const auto lo = static_cast<float>(config_.depth_min_m),
               hi = static_cast<float>(config_.depth_max_m);
    std::uint32_t lo_bits, hi_bits;
    std::memcpy(&lo_bits, &lo, sizeof lo);
    std::memcpy(&hi_bits, &hi, sizeof hi);
    const std::int64_t inf_bits = 0x7f800000;
    downsample(reinterpret_cast<const std::uint32_t*>(image.bytes.data()),
               F32Band{lo_bits, std::int64_t{hi_bits} - lo_bits, inf_bits - lo_bits}, 1.0);
  }
  back_project_cells(metres_per_unit, is_u16);
  find_edges();
  return error_;
}

void DepthProcessor::back_project_cells(double metres_per_unit, bool is_u16) {
  const int w = config_.ds_width_px, h = config_.ds_height_px;
  const Eigen::Matrix3f rotation = world_from_camera_.linear().cast<float>();
  const Eigen::Vector3f translation = world_from_camera_.translation().cast<float>();
  const double inv_fx = 1.0 / camera_.fx_px, inv_fy = 1.0 / camera_.fy_px;
  const int x0 = static_cast<int>(std::floor(w * 0.5 * (1.0 - config_.blind_center_fraction)));
  const int x1 = static_cast<int>(std::ceil(w * 0.5 * (1.0 + config_.blind_center_fraction)));
  const int y0 = static_cast<int>(std::floor(h * 0.5 * (1.0 - config_.blind_center_fraction)));
  const int y1 = static_cast<int>(std::ceil(h * 0.5 * (1.0 + config_.blind_center_fraction)));
  center_cells_ = 0;
  center_unseen_cells_ = 0;
  obstacle_count_ = 0;
  for (int cy = 0; cy < h; ++cy) {
    for (int cx = 0; cx < w; ++cx) {
      const std::size_t cell = static_cast<std::size_t>(cy * w + cx);
      const bool kept = cell_u_[cell] >= 0;
      if (cx >= x0 && cx < x1 && cy >= y0 && cy < y1) {
        ++center_cells_;
        if (!kept && !cell_far_[cell]) ++center_unseen_cells_;
      }
      if (!kept) continue;
      // Exact depth of the kept pixel, from its key (the raw u16 value or the f32 bit
      // pattern, kept by the downsample): the same value as reading the pixel again,
      // without a second, scattered pass over the full-resolution image.
      const std::int32_t key = cell_key_[cell];
      float metres_f32;
      std::memcpy(&metres_f32, &key, sizeof metres_f32);
      const double z = is_u16 ? key * metres_per_unit : static_cast<double>(metres_f32);
      const int u = cell_u_[cell], v = cell_v_[cell];
      const Eigen::Vector3f camera_point(static_cast<float>((u - camera_.cx_px) * inv_fx * z),
                                         static_cast<float>((v - camera_.cy_px) * inv_fy * z),
                                         static_cast<float>(z));
      obstacle_points_[obstacle_count_++] = rotation * camera_point + translation;
    }
  }
  blind_ = center_cells_ == 0 || static_cast<double>(center_unseen_cells_) >
                                     config_.blind_unseen_fraction * center_cells_;
}

void DepthProcessor::find_edges() {
  // Dilation = min-filter on depth: near obstacles grow by (kernel - 1) / 2 cells.
  min_filter_.apply(depth_ds_, kernel_px_, dilated_);
  // The nearest dilated depth among the 3x3 neighbours, for the outer-side test below.
  min_filter_.apply(dilated_, 3, near3_);
  const double range = config_.depth_max_m - config_.depth_min_m;
  dilated_.convertTo(gray_, CV_8U, 254.0 / range, -config_.depth_min_m * 254.0 / range);
  canny_detector_.run(gray_, config_.canny_low, config_.canny_high,
                      canny_);  // = cv::Canny, aperture 3, L1

  // Canny marks the border on either side of a depth step. Take, around each Canny pixel,
  // the pixels on the OUTER side (their dilated depth is edge_min_step_m beyond their
  // nearest neighbour's): they are outside the dilated obstacle and next to it.
  const int w = config_.ds_width_px, h = config_.ds_height_px;
  const auto step = static_cast<float>(config_.edge_min_step_m);
  const auto max_depth = static_cast<float>(config_.depth_max_m);
  fill<std::uint8_t>(edge_mask_, 0);
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* canny_row = canny_.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      if (!canny_row[x]) continue;
      for (int ny = std::max(0, y - 1); ny <= std::min(h - 1, y + 1); ++ny)
        for (int nx = std::max(0, x - 1); nx <= std::min(w - 1, x + 1); ++nx) {
          const float near = near3_.at<float>(ny, nx);
          if (near <= max_depth && dilated_.at<float>(ny, nx) - near >= step)
            edge_mask_.at<std::uint8_t>(ny, nx) = 1;
        }
    }
  }
  const Eigen::Matrix3f rotation = world_from_camera_.linear().cast<float>();
  const Eigen::Vector3f translation = world_from_camera_.translation().cast<float>();
  edge_count_ = 0;
  for (int y = 0; y < h; ++y) {
    const double v = 0.5 * (cell_y_begin_[static_cast<std::size_t>(y)] +
                            cell_y_begin_[static_cast<std::size_t>(y) + 1] - 1);
    for (int x = 0; x < w; ++x) {
      if (!edge_mask_.at<std::uint8_t>(y, x)) continue;
      const double u = 0.5 * (cell_x_begin_[static_cast<std::size_t>(x)] +
                              cell_x_begin_[static_cast<std::size_t>(x) + 1] - 1);
      const double z = near3_.at<float>(y, x);
      const Eigen::Vector3f camera_point(
          static_cast<float>((u - camera_.cx_px) / camera_.fx_px * z),
          static_cast<float>((v - camera_.cy_px) / camera_.fy_px * z), static_cast<float>(z));
      edge_points_[edge_count_++] = rotation * camera_point + translation;
    }
  }
}

models::FrameCloud DepthProcessor::frame_cloud() const {
  models::FrameCloud c;
  c.obstacle_points = obstacle_points_.data();
  c.obstacle_count = obstacle_count_;
  c.edge_points = edge_points_.data();
  c.edge_count = edge_count_;
  c.fov = error_ == FrameError::kNone ? fov_ : models::FieldOfView();
  c.vehicle_position_m = body_position_m_;
  c.vehicle_forward = body_forward_;
  c.blind = blind_;
  return c;
}

}  // namespace kestrel::perception
