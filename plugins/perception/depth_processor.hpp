#pragma once
// Depth image -> world points for the dual KD-trees (paper section IV), without any notion
// of tasks: the perception plugin calls it once per frame, tests and benchmarks call it
// directly on synthetic and real frames.
//
//   1. Conservative downsample to ds_width x ds_height (64 x 48): each cell keeps its
//      NEAREST valid depth and the pixel it came from, so a 1-px pole survives.
//   2. Obstacle points: each valid cell back-projected AT ITS KEPT PIXEL with its kept depth
//      (exact surface points; the downsampling bound is below).
//   3. Edge points: the downsampled depth is dilated by a min-filter (near obstacles grow)
//      with the kernel of the paper's eq. (1), quantised to 8 bits, Canny'd; around each
//      Canny pixel the pixels on the OUTER side of a dilated border (their dilated depth is
//      at least edge_min_step_m farther than their nearest 3x3 neighbour) become edge
//      points, back-projected at the cell centre at the dilated depth of the obstacle they
//      border: points in free space, just outside the dilated obstacle.
//   4. Blind: the central region's cells that saw nothing (0, NaN, too near, 65535 — but
//      not "beyond depth_max", which is seen free space) exceed blind_unseen_fraction.
//
// Downsampling bound. Every valid full-resolution pixel p of a cell has the cell's kept
// point k with depth z_k <= z_p, and k lies within one cell footprint of p's ray at depth
// z_k: lateral distance <= sqrt(cw^2 + ch^2) * z_k / f (cw x ch pixels per cell, f the
// full-resolution focal length). So the map never loses a cell that had any valid pixel,
// and it errs towards nearer obstacles within a cell, never farther ones.
//
// The camera is the frame's own (msg::DepthFrame: intrinsics and mount, set by its maker),
// checked on every frame; the cell bounds and the dilation kernel follow it.
//
// Real-time: everything is preallocated in the constructor (point buffers, cv::Mat
// scratch images, rows up to max_image_width_px); process() does no I/O, no locking and
// no heap allocation, whatever camera the frame names. The
// dilation is our own min-filter (SquareMinFilter below) and the edge detector our own
// Canny (canny.hpp: pixel for pixel cv::Canny's output, without its per-call scratch).
#include <opencv2/core.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "executive/base/params.hpp"
#include "models/obstacle_map/obstacle_map.hpp"
#include "plugins/messages/messages.hpp"
#include "plugins/perception/canny.hpp"

namespace kestrel::perception {

// Everything perception.yaml holds, in SI units (see that file for each key). The camera
// (intrinsics, mount) is not here: each frame carries its own (msg::DepthFrame).
struct PerceptionConfig {
  // The widest depth image accepted (the per-row scratch is sized for it).
  int max_image_width_px = 4096;
  double depth_min_m = 0.1;
  double depth_max_m = 20.0;
  // Downsampling.
  int ds_width_px = 64;
  int ds_height_px = 48;
  // Dilation, eq. (1).
  double safe_distance_m = 0.2;
  double speed_mps = 5.0;
  double mpc_dt_s = 0.033;
  int dilation_kernel_max_px = 15;
  // Edges.
  double canny_low = 10;
  double canny_high = 30;
  double edge_min_step_m = 0.5;
  // Blind.
  double blind_center_fraction = 0.5;
  double blind_unseen_fraction = 0.5;
  // Map.
  models::KeyframePolicy keyframes;
  int kd_tree_leaf_size = static_cast<int>(models::PointCloudTree::kDefaultLeafSize);
  int map_pool_size = 6;

  // Reads a full parameter map (the defaults overlaid by the task's params); throws
  // ConfigError naming file, line and key.
  static PerceptionConfig from_params(const Params& params);
  // The defaults compiled in from plugins/perception/perception.yaml.
  static Params default_params();

  // A frame's focal length in downsampled pixels (fx * ds_width / width).
  double downsampled_focal_px(const msg::CameraIntrinsics& camera) const {
    return camera.fx_px * ds_width_px / camera.width_px;
  }
  // Eq. (1) for a frame's camera: r = 2 floor(0.5 d_s / (v_f dt) f_pix) + 1 with f_pix in
  // downsampled pixels, clamped to [1, dilation_kernel_max_px] (eq. (1) alone exceeds the
  // 64-px image below about 4 m/s with d_s = 0.2 and f = 320 px at 640 px).
  int dilation_kernel_px(const msg::CameraIntrinsics& camera) const;
  // Paper's value before clamping (for logs and docs).
  int dilation_kernel_unclamped_px(const msg::CameraIntrinsics& camera) const;
};

// The body <- camera transform of a mount.
Eigen::Isometry3d body_from_camera(const msg::CameraMount& mount);

// Min-filter of a CV_32F image over a k x k square (k odd), edge pixels replicated: the
// same result as cv::erode with a rectangular kernel and BORDER_REPLICATE (tests compare
// them), without OpenCV's per-call allocations. Rows, then columns, each a sliding
// minimum by doubling — minima over 1, 2, 4, ... consecutive pixels, then two overlapping
// windows of the largest power of two make k — so a pass costs floor(log2 k) + 1 vectorised
// sweeps instead of k - 1 (15 px: 4 instead of 14). Buffers are sized at construction for
// images up to max_width x max_height and kernels up to max_k; apply() allocates nothing.
class SquareMinFilter {
 public:
  SquareMinFilter(int max_width, int max_height, int max_k);
  // dst must be src-sized CV_32F (continuous) and distinct from src; throws
  // std::invalid_argument when src or k exceed the sizes given at construction.
  void apply(const cv::Mat& src, int k, cv::Mat& dst);

 private:
  int max_width_, max_height_, max_k_;
  std::vector<float> pad_, tmp_a_, tmp_b_, rows_;  // rows_: the row pass's result
};

enum class FrameError : std::uint8_t {
  kNone = 0,
  kNoImage,        // the frame's image handle is empty
  kBadIntrinsics,  // not finite, fx/fy <= 0, or a size below the downsampled grid or above
                   // max_image_width_px
  kBadMount,       // not finite, or the rotation is not one (orthonormal, determinant +1)
  kWrongSize,      // the image's width/height differ from the frame's intrinsics
  kWrongEncoding,  // unknown encoding value
  kShortBuffer,    // fewer bytes than width * height * bytes per pixel
  kBadScale,       // u16 scale not finite and > 0
  kBadPose,        // NaN/inf position or orientation, or a non-unit quaternion
  kCount,          // the number of values above (per-reason counters), not an error
};
const char* to_string(FrameError error);

class DepthProcessor {
 public:
  explicit DepthProcessor(const PerceptionConfig& config);

  // Processes one frame taken by `camera` mounted as `mount`, captured at body pose
  // (position, orientation: body -> world). The frame's camera is checked first (finite,
  // fx, fy > 0, the image's size); on any error nothing is back-projected and the result
  // is blind (never a crash).
  FrameError process(const msg::DepthImage& image, const msg::CameraIntrinsics& camera,
                     const msg::CameraMount& mount, const Eigen::Vector3d& body_position_m,
                     const Eigen::Quaterniond& body_orientation);

  // The last result, ready for ObstacleMapBuilder::build(); points valid until the next
  // process().
  models::FrameCloud frame_cloud() const;

  const PerceptionConfig& config() const { return config_; }
  // The last accepted frame's camera, and its dilation kernel (eq. (1), 0 before the first).
  const msg::CameraIntrinsics& camera() const { return camera_; }
  int kernel_px() const { return kernel_px_; }
  bool blind() const { return blind_; }
  FrameError error() const { return error_; }
  std::size_t obstacle_count() const { return obstacle_count_; }
  std::size_t edge_count() const { return edge_count_; }
  const Eigen::Vector3f* obstacle_points() const { return obstacle_points_.data(); }
  const Eigen::Vector3f* edge_points() const { return edge_points_.data(); }
  int center_cells() const { return center_cells_; }
  int center_unseen_cells() const { return center_unseen_cells_; }
  const models::FieldOfView& field_of_view() const { return fov_; }
  const Eigen::Isometry3d& world_from_camera() const { return world_from_camera_; }

  // Intermediate images (ds_height x ds_width): nearest depth per cell in metres (kFar
  // where the cell has no valid depth), its dilation, the 8-bit image Canny saw, Canny's
  // output and the edge-point mask.
  const cv::Mat& downsampled_depth() const { return depth_ds_; }
  const cv::Mat& dilated_depth() const { return dilated_; }
  const cv::Mat& dilated_8bit() const { return gray_; }
  const cv::Mat& canny_edges() const { return canny_; }
  const cv::Mat& edge_mask() const { return edge_mask_; }
  // The full-resolution pixel a cell kept (-1, -1 when the cell has no valid depth).
  Eigen::Vector2i kept_pixel(int cell_x, int cell_y) const;
  // First full-resolution column / row of each cell (size ds + 1: the last is the end), for
  // the last accepted frame's size.
  const std::vector<int>& cell_x_begin() const { return cell_x_begin_; }
  const std::vector<int>& cell_y_begin() const { return cell_y_begin_; }

  // Depth stored for cells without a valid depth: finite, beyond every valid depth and
  // above the 8-bit range (so it saturates to 255 rather than overflowing).
  float far_value_m() const { return far_m_; }

 private:
  template <typename Pixel, typename BandT>
  void downsample(const Pixel* pixels, BandT band, double metres_per_unit);
  void back_project_cells(double metres_per_unit, bool is_u16);
  void find_edges();
  void fail(FrameError error);
  FrameError check_camera(const msg::CameraIntrinsics& camera, const msg::CameraMount& mount) const;
  void use_camera(const msg::CameraIntrinsics& camera);

  PerceptionConfig config_;
  msg::CameraIntrinsics camera_;  // of the last accepted frame; cell bounds follow it
  Canny8u canny_detector_;
  int kernel_px_ = 0;
  float far_m_ = 0;
  std::vector<int> cell_x_begin_, cell_y_begin_;
  // Column-wise minimum over one band of rows (the vectorised first pass), in the keys of
  // the frame's encoding (depth_processor.cpp: Band).
  std::vector<std::uint16_t> column_min_u16_;
  std::vector<std::uint32_t> column_min_u32_;
  std::vector<std::uint16_t> column_row_u16_;
  std::vector<std::uint32_t> column_row_u32_;
  // Per cell: the kept pixel's column and row (-1, -1: no valid depth) and whether it saw
  // beyond depth_max.
  std::vector<std::int32_t> cell_u_, cell_v_;
  std::vector<std::uint8_t> cell_far_;
  std::vector<std::int32_t> cell_key_;  // the kept pixel's key (its exact depth)
  cv::Mat depth_ds_, dilated_, near3_, gray_, canny_, edge_mask_;
  SquareMinFilter min_filter_;  // the dilation and the 3 x 3 nearest neighbour
  std::vector<Eigen::Vector3f> obstacle_points_, edge_points_;
  std::size_t obstacle_count_ = 0, edge_count_ = 0;
  Eigen::Isometry3d world_from_camera_ = Eigen::Isometry3d::Identity();
  models::FieldOfView fov_;
  Eigen::Vector3d body_position_m_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d body_forward_ = Eigen::Vector3d::UnitX();
  bool blind_ = true;
  FrameError error_ = FrameError::kNone;
  int center_cells_ = 0, center_unseen_cells_ = 0;
};

}  // namespace kestrel::perception
