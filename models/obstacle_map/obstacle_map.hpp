#pragma once
// The dual KD-tree obstacle map (paper section IV): an Obstacle KD-tree of world points
// from the current depth frame and its keyframes, an Edge KD-tree of points just outside
// the dilated obstacle borders, and a blind flag. Perception builds it into a pool slot
// (ObstacleMapBuilder below); the MPC queries it through a Handle<ObstacleMap>.
//
// Immutability: a published map is never written again. Its keyframes are Handles into the
// builder's Pool<Keyframe>; pruning a keyframe makes a NEW pruned keyframe in another slot,
// so a reader holding an older snapshot keeps seeing the old one unchanged.
//
// Queries are const, allocation-free, spawn no thread and are safe from several reader
// threads at once. Work per query is bounded: one KD-tree search of the current frame and,
// when needed, at most max_keyframes more searches (each skipped when its bounding box,
// its own view frustum or its range shell — no point nearer its camera centre than
// Keyframe::min_range_m — is farther than the current M-th candidate; the box and shell
// tests run first for sixteen keyframes at a time, KeyframeBounds below).
//
// Which trees a query searches (paper IV-2, with one strengthening): the current frame
// always; the keyframes when the query point is outside the current field of view — and
// also when it is inside but the M-th current candidate is farther than the point's
// distance to the field-of-view boundary (an obstacle just outside the view could then be
// nearer than anything the current frame sees). Inside the view the current frame is
// otherwise authoritative: keyframes may hold stale points it no longer sees.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "executive/base/pool.hpp"
#include "models/obstacle_map/point_cloud_tree.hpp"

namespace kestrel::models {

// The viewing frustum of one depth frame in the world: the image rectangle (pixel edges
// -0.5 .. width-0.5) and the depth range [near_m, far_m] along the optical axis.
// Camera frame: x right, y down, z forward (optical axis), as OpenCV.
class FieldOfView {
 public:
  // Unlimited: contains every point (maps built from bare point lists).
  FieldOfView() = default;
  static FieldOfView from_camera(const Eigen::Isometry3d& world_from_camera, double fx, double fy,
                                 double cx, double cy, int width, int height, double near_m,
                                 double far_m);

  bool unlimited() const { return unlimited_; }
  // Distance from p to the frustum boundary when p is inside (>= 0), negative outside
  // (the magnitude outside is only a lower bound). +inf when unlimited.
  double inside_margin(const Eigen::Vector3d& p_world) const;
  bool contains(const Eigen::Vector3d& p_world) const { return inside_margin(p_world) >= 0.0; }
  const Eigen::Isometry3d& world_from_camera() const { return world_from_camera_; }
  const Eigen::Isometry3d& camera_from_world() const { return camera_from_world_; }
  // The pinhole model it was made from (full-resolution pixels; meaningless when unlimited).
  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  bool unlimited_ = true;
  double fx_ = 1.0, fy_ = 1.0, cx_ = 0.0, cy_ = 0.0;
  int width_ = 0, height_ = 0;
  Eigen::Isometry3d world_from_camera_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d camera_from_world_ = Eigen::Isometry3d::Identity();
  // Inward unit normals of the four side planes (through the camera centre), camera frame.
  // Zero when unlimited (unused then), so copying a default FieldOfView reads no
  // uninitialised doubles (GCC's -Wuninitialized under -fsanitize=undefined).
  Eigen::Vector3d side_normals_[4] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                      Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  double near_m_ = 0.0;
  double far_m_ = std::numeric_limits<double>::infinity();
};

// One frame's obstacle points with their KD-tree and where they were seen from. The
// current frame of a map is a Keyframe slot too, so promoting it to a keyframe is a
// handle copy, not a rebuild.
//
// A pruned keyframe (paper IV-2: its points near the new keyframe removed) is a new
// version in another slot. It keeps searching the KD-tree of the version it was pruned
// from (no rebuild; only a version that already borrows a tree gets its own when pruned
// again, so masks never stack): `cloud` then holds only its surviving points
// (for counts, bounds, iteration; no index of its own) and `removed` marks the points of
// the shared tree that are no longer part of it. Queries skip those, so the answers are
// those of a tree over the survivors.
struct Keyframe {
  PointCloudTree cloud;
  FieldOfView fov;
  Eigen::Vector3d vehicle_position_m = Eigen::Vector3d::Zero();
  std::int64_t frame_index = -1;  // the builder's frame counter when it was captured
  // Distance from the camera centre (fov.world_from_camera()) to the nearest of its points:
  // no point is nearer to q than min_range_m - |q - centre| (a cull for queries).
  double min_range_m = 0.0;
  bool shares_tree = false;           // searches KeyframeRef::tree with `removed` skipped
  std::vector<std::uint8_t> removed;  // per point of the shared tree (reserved)
};

// A keyframe as a map holds it: the version, and the slot whose KD-tree it searches
// (the same slot unless the version shares its predecessor's tree). Holding both keeps
// the shared tree alive exactly as long as some map or the live list needs it.
struct KeyframeRef {
  Handle<Keyframe> keyframe;
  Handle<Keyframe> tree;
};

// Lower bounds on the squared distance from a query point to the points of each keyframe
// of a map, for a block of kBlock keyframes at once: the culls' data side by side (one
// float plane per quantity, padded to whole blocks), so that the loop vectorises and a
// query skips a keyframe it cannot use without touching the keyframe itself. A bound is
// the larger of the keyframe's bounding-box distance and its range shell
// (Keyframe::min_range_m - |q - camera centre|), rounded down with room for float
// rounding: every point of the keyframe, at the squared distance nanoflann computes for
// it, is at least that far. The current frame's own entry and empty keyframes get +inf.
// The map fills it at build time within a reserved capacity (no allocation after).
class KeyframeBounds {
 public:
  static constexpr int kBlock = 16;

  void reserve(std::size_t max_keyframes);
  void clear();
  // Appends the bounds of the next keyframe of the map's list; `skip`: always +inf.
  void push_back(const Keyframe& kf, bool skip);
  std::size_t size() const { return size_; }
  // Bounds for keyframes [kBlock * block, kBlock * block + kBlock) into out[0..kBlock)
  // (entries past size() are +inf).
  void lower_bounds_sq(const Eigen::Vector3f& q, std::size_t block, float* out) const;

 private:
  std::size_t size_ = 0;
  // Padded to whole blocks; a padding or skipped entry has an empty box (lo +inf, hi -inf).
  std::vector<float> lo_x_, lo_y_, lo_z_, hi_x_, hi_y_, hi_z_;
  std::vector<float> centre_x_, centre_y_, centre_z_, min_range_m_;
  std::array<std::vector<float>*, 10> planes();  // every plane above, for reserve and clear
};

class ObstacleMap {
 public:
  static constexpr int kMaxNearest = 16;

  ObstacleMap();
  ObstacleMap(const ObstacleMap&) = delete;
  ObstacleMap& operator=(const ObstacleMap&) = delete;

  // Up to m (<= kMaxNearest) nearest obstacle points to p, nearest first, equal distances
  // in (x, y, z) order (so the answer does not depend on the trees' layout); returns how
  // many were found (0 when the map is empty). Searches the current frame first and the
  // keyframes when p is outside the current field of view (paper IV-2; see above).
  int nearest_obstacles(const Eigen::Vector3d& p, int m, Eigen::Vector3d* points,
                        double* distances_m) const;
  // The nearest Edge KD-tree point to p (ties as above); false when there are no edge points.
  bool nearest_edge(const Eigen::Vector3d& p, Eigen::Vector3d* edge_point,
                    double* distance_m = nullptr) const;
  // Distance to the nearest obstacle point; +inf when the map is empty.
  double nearest_distance(const Eigen::Vector3d& p) const;
  // nearest_distance(p) exactly when that is < limit_m, otherwise +inf (same trees as
  // nearest_obstacles). For "is anything nearer than limit_m?" tests: the capped search
  // prunes almost every subtree in free space (plugins/mpc, docs/mpc.md).
  double nearest_distance_within(const Eigen::Vector3d& p, double limit_m) const;
  // True when the frame could not see (most of the centre invalid): the MPC must treat a
  // blind map as unsafe, never as free space.
  bool blind() const;

  std::size_t obstacle_point_count() const;  // current frame + keyframes (excluding the
                                             // current frame's own keyframe copy)
  std::size_t edge_point_count() const;
  std::size_t keyframe_count() const;

  // Builds a single-frame map from given points (tests, synthetic snapshots); the field
  // of view is unlimited, so every query uses these points. Allocates (test use).
  void build_from_points(const std::vector<Eigen::Vector3d>& obstacle_points,
                         const std::vector<Eigen::Vector3d>& edge_points, bool blind = false);

  // Inspection (tests, logs).
  const Keyframe& current_frame() const;
  const PointCloudTree& edges() const { return edges_; }
  const Keyframe& keyframe(std::size_t i) const { return *keyframes_[i].keyframe; }  // oldest first
  std::int64_t frame_index() const { return current_frame().frame_index; }

 private:
  friend class ObstacleMapBuilder;
  void reserve(std::size_t max_points, std::size_t max_edge_points, std::size_t max_keyframes,
               std::size_t kd_leaf_size);
  void reset();
  // visit(k, bound_sq) for every keyframe index k, newest first, with the KeyframeBounds
  // lower bound of q's squared distance to it (the queries' keyframe loop).
  template <typename Visit>
  void for_each_keyframe_newest_first(const Eigen::Vector3f& q, Visit&& visit) const {
    float bound_sq[KeyframeBounds::kBlock];
    const std::size_t n = keyframes_.size();
    for (std::size_t block = (n + KeyframeBounds::kBlock - 1) / KeyframeBounds::kBlock;
         block-- > 0;) {
      keyframe_bounds_.lower_bounds_sq(q, block, bound_sq);
      const std::size_t first = block * KeyframeBounds::kBlock;
      for (std::size_t k = std::min(n, first + KeyframeBounds::kBlock); k-- > first;)
        visit(k, bound_sq[k - first]);
    }
  }

  Handle<Keyframe> current_;  // empty: own_frame_ is the current frame
  Keyframe own_frame_;        // used by build_from_points and when the keyframe pool is dry
  PointCloudTree edges_;
  std::vector<KeyframeRef> keyframes_;  // oldest first; reserved to max_keyframes
  KeyframeBounds keyframe_bounds_;      // one entry per keyframes_ entry, same order
  bool blind_ = false;
};

// ---- building (perception side) ---------------------------------------------------

// Paper IV-2 multi-frame strategy; values from the public reference configuration.
struct KeyframePolicy {
  bool enabled = true;     // false: single-frame maps (ablation)
  double th_dist_m = 0.1;  // a keyframe point "differs" when farther than this from the frame
  int th_count = 10;       // new keyframe when at least this many points differ
  int max_keyframes = 100;
  // How "is a current point within th_dist_m?" is answered: true through the current
  // frame's image (FrameCoverage below), false by a KD-tree search per point (the old
  // way, kept for the equivalence tests). Both give the same answers.
  bool coverage_by_projection = true;
};

// "Has the current frame a point within r of p?" answered through the frame's own image
// instead of its KD-tree: the test of paper IV-2 behind keyframe creation and pruning,
// asked for every point of the previous keyframe on every frame.
//
// build() puts the frame's points into the bins of a kGridWidth x kGridHeight grid over its
// own image, by the pixel they project to: one point per bin (a depth frame has one point
// per downsampled cell), stored as three coordinate planes, so that a row of bins is a
// contiguous run of floats compared without a branch. any_within(p, r) projects p and
// scans only the bins that the ball of radius r around p can project into — in camera
// coordinates x_q/z_q - x_p/z_p <= r sqrt(x_p^2 + z_p^2) / (z_p (z_p - r)) for every q in
// the ball, likewise for y, plus a pixel of margin for rounding — and compares squared
// float distances exactly as nanoflann's search does (dist < r^2). So the answer equals
// PointCloudTree::any_within on the same frame (tests compare both on real sequences).
// Falls back to the tree when the frame's field of view is unlimited, when p is within
// 2 r of the camera plane or behind it, or when the window is wider than kMaxBins bins.
// Points of the frame that do not project into the image (behind the camera, outside the
// image by more than a pixel), and any second point of a bin, are kept in a side list
// checked on every call (empty for a depth frame; correct, if slower, for any cloud).
// reserve() once; build() and any_within() allocate nothing.
class FrameCoverage {
 public:
  static constexpr int kGridWidth = 64;
  static constexpr int kGridHeight = 48;
  static constexpr int kMaxBins = 256;
  static constexpr float kMarginPx = 1.0f;  // rounding of the float projections (far below a pixel)

  void reserve(std::size_t max_points);
  void build(const Keyframe& frame);
  bool any_within(const Eigen::Vector3f& p, float radius) const;
  // any_within(points[i], radius) for every i < n, into covered[i] (0 or 1): the same
  // answers, with the projections and windows of each block of points computed side by
  // side (a loop the compiler vectorises).
  void any_within(const Eigen::Vector3f* points, std::size_t n, float radius,
                  std::uint8_t* covered) const;
  // Calls answered by the tree instead of the grid since build() (for tests and docs).
  std::size_t tree_fallbacks() const { return tree_fallbacks_; }
  // Points in the side list since build() (for tests).
  std::size_t side_list_size() const { return side_.size(); }

 private:
  // One image axis in pixel coordinates, cut into bins. Both are branch-free (they run in
  // vectorised loops) and bin_of is monotone, which is all a window needs: a point that
  // projects into [lo, hi] lands in a bin in [bin_of(lo), bin_of(hi)].
  struct Axis {
    float min = 0, max = 0, bins_per_px = 1;
    int bins = 1;
    // The bin of pixel coordinate px, clamped into the image (std::clamp's result, written
    // as max and min so that it vectorises).
    int bin_of(float px) const {
      const float clamped = std::min(std::max(px, min), max);
      return std::min(static_cast<int>((clamped - min) * bins_per_px), bins - 1);
    }
    // True when [lo, hi] misses the image by more than the rounding margin.
    bool misses(float lo, float hi) const {
      return (hi < min - kMarginPx) | (lo > max + kMarginPx);
    }
  };
  // Where to look for points near one query point.
  struct Window {
    enum Kind : std::uint8_t { kBins, kSideListOnly, kTree } kind = kTree;
    int x0 = 0, x1 = -1, y0 = 0, y1 = -1;   // bins, inclusive
    int centre_column = 0, centre_row = 0;  // the bin of p's own pixel (clamped into the window)
  };
  static constexpr int kBlock = 16;  // points whose windows are computed together
  // Camera coordinates of count (<= kBlock) world points, one array per axis.
  void to_camera(const Eigen::Vector3f* points, int count, float* x, float* y, float* z) const;
  void windows(const Eigen::Vector3f* points, int count, float radius, Window* out) const;
  bool answer(const Eigen::Vector3f& p, float radius, const Window& window) const;
  bool row_has_point_within(const Eigen::Vector3f& p, float radius_sq, int row, int x0,
                            int x1) const;

  const Keyframe* frame_ = nullptr;
  bool use_grid_ = false;
  Eigen::Matrix3f rotation_ = Eigen::Matrix3f::Identity();  // camera <- world
  Eigen::Vector3f translation_ = Eigen::Vector3f::Zero();
  float fx_ = 1, fy_ = 1, cx_ = 0, cy_ = 0;
  Axis u_axis_, v_axis_;  // pixel edges of the image: [-0.5, width - 0.5] etc.
  // kGridWidth * kGridHeight bins each; an empty bin holds +inf (never within a radius).
  std::vector<float> bin_x_, bin_y_, bin_z_;
  std::vector<std::uint32_t> side_;  // indices of points not in a bin of their own
  mutable std::size_t tree_fallbacks_ = 0;
};

// One processed depth frame, as perception hands it over (world points, float).
struct FrameCloud {
  const Eigen::Vector3f* obstacle_points = nullptr;
  std::size_t obstacle_count = 0;
  const Eigen::Vector3f* edge_points = nullptr;
  std::size_t edge_count = 0;
  FieldOfView fov;
  Eigen::Vector3d vehicle_position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d vehicle_forward = Eigen::Vector3d::UnitX();  // body x in world, unit
  bool blind = false;
};

struct ObstacleMapStats {
  std::int64_t frames = 0;
  std::int64_t keyframes_created = 0;
  std::int64_t keyframes_pruned = 0;         // replaced by a pruned copy
  std::int64_t keyframes_pruned_shared = 0;  // ... that kept searching its predecessor's tree
  std::int64_t keyframe_points_pruned = 0;
  std::int64_t keyframes_dropped_behind = 0;
  std::int64_t keyframes_dropped_empty = 0;   // pruned to nothing
  std::int64_t keyframes_dropped_oldest = 0;  // max_keyframes reached
  std::int64_t keyframe_pool_exhausted = 0;   // a keyframe step skipped: no free slot
  std::int64_t map_pool_exhausted = 0;        // a frame skipped: every map still held
  std::int64_t points_dropped = 0;            // beyond the reserved capacity
};

// Owns the Pool<ObstacleMap> and the Pool<Keyframe>; build() turns one FrameCloud into a
// published, immutable snapshot. Sizes are fixed at construction (configure time):
//   maps: map_pool_capacity slots (writer + the readers' holdings, e.g. MPC 1 + channel 2);
//   keyframes: 3 * max_keyframes + 3 * map_pool_capacity + 4 slots, enough for the live
//   list with the trees its pruned versions share (<= 2 slots per keyframe), the
//   keyframes still referenced by older snapshots (<= 2 new versions per frame) and one
//   long-held snapshot. When it still runs dry the keyframe step of that frame is
//   skipped and counted (never an allocation, never a crash).
// build() is single-producer (one perception task). Allocation: none, except nanoflann's
// node pools inside the tree builds (see point_cloud_tree.hpp).
class ObstacleMapBuilder {
 public:
  // kd_leaf_size: points per leaf of every KD-tree it builds (>= 1).
  ObstacleMapBuilder(const KeyframePolicy& policy, std::size_t max_points_per_frame,
                     std::size_t max_edge_points, std::size_t map_pool_capacity,
                     std::size_t kd_leaf_size = PointCloudTree::kDefaultLeafSize);

  // Empty handle when the map pool is exhausted (counted).
  Handle<ObstacleMap> build(const FrameCloud& frame);

  const ObstacleMapStats& stats() const { return stats_; }
  const KeyframePolicy& policy() const { return policy_; }
  std::size_t keyframe_count() const { return keyframes_.size(); }
  const Pool<ObstacleMap>& map_pool() const { return maps_; }
  const Pool<Keyframe>& keyframe_pool() const { return keyframe_pool_; }

 private:
  void update_keyframes(const Handle<Keyframe>& current, const FrameCloud& frame);
  static double min_range(const Keyframe& kf);  // sets Keyframe::min_range_m
  static bool wholly_behind(const Keyframe& kf, const Eigen::Vector3d& position,
                            const Eigen::Vector3d& forward);

  KeyframePolicy policy_;
  std::size_t max_points_;
  FrameCoverage coverage_;  // of the current frame, rebuilt per frame when keyframes compare
  std::vector<std::uint8_t> covered_;  // per point of the last keyframe (reserved)
  Pool<ObstacleMap> maps_;
  Pool<Keyframe> keyframe_pool_;
  std::vector<KeyframeRef> keyframes_;  // the live list, oldest first
  ObstacleMapStats stats_;
};

}  // namespace kestrel::models
