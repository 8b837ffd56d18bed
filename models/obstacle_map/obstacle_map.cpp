#include "models/obstacle_map/obstacle_map.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>
#include <limits>

namespace kestrel::models {
// ---- FieldOfView --------------------------------------------------------------------

FieldOfView FieldOfView::from_camera(const Eigen::Isometry3d& world_from_camera, double fx,
                                     double fy, double cx, double cy, int width, int height,
                                     double near_m, double far_m) {
  FieldOfView fov;
  fov.unlimited_ = false;
  fov.world_from_camera_ = world_from_camera;
  fov.camera_from_world_ = world_from_camera.inverse();
  fov.near_m_ = near_m;
  fov.far_m_ = far_m;
  fov.fx_ = fx;
  fov.fy_ = fy;
  fov.cx_ = cx;
  fov.cy_ = cy;
  fov.width_ = width;
  fov.height_ = height;
  // Image edges as slopes x/z (u = fx x/z + cx): left -0.5, right width-0.5, same in v.
  const double left = (-0.5 - cx) / fx, right = (width - 0.5 - cx) / fx;
  const double top = (-0.5 - cy) / fy, bottom = (height - 0.5 - cy) / fy;
  // Inside means x - left z >= 0, right z - x >= 0, y - top z >= 0, bottom z - y >= 0.
  fov.side_normals_[0] = Eigen::Vector3d(1, 0, -left).normalized();
  fov.side_normals_[1] = Eigen::Vector3d(-1, 0, right).normalized();
  fov.side_normals_[2] = Eigen::Vector3d(0, 1, -top).normalized();
  fov.side_normals_[3] = Eigen::Vector3d(0, -1, bottom).normalized();
  return fov;
}

double FieldOfView::inside_margin(const Eigen::Vector3d& p_world) const {
  if (unlimited_) return std::numeric_limits<double>::infinity();
  const Eigen::Vector3d p = camera_from_world_ * p_world;
  // The frustum is convex (an intersection of half-spaces), so for an inside point the
  // distance to its boundary is the smallest distance to one of its planes.
  double margin = std::min(p.z() - near_m_, far_m_ - p.z());
  for (const auto& n : side_normals_) margin = std::min(margin, n.dot(p));
  return margin;
}

// ---- KeyframeBounds -------------------------------------------------------------------

namespace {
constexpr float kFloatInfinity = std::numeric_limits<float>::infinity();
}  // namespace

std::array<std::vector<float>*, 10> KeyframeBounds::planes() {
  return {&lo_x_, &lo_y_,     &lo_z_,     &hi_x_,     &hi_y_,
          &hi_z_, &centre_x_, &centre_y_, &centre_z_, &min_range_m_};
}

void KeyframeBounds::reserve(std::size_t max_keyframes) {
  const std::size_t padded = (max_keyframes + kBlock - 1) / kBlock * kBlock + kBlock;
  for (auto* plane : planes()) plane->reserve(padded);
  clear();
}

void KeyframeBounds::clear() {
  size_ = 0;
  for (auto* plane : planes()) plane->clear();
}

void KeyframeBounds::push_back(const Keyframe& kf, bool skip) {
  if (size_ % kBlock == 0) {
    // Open a whole block of padding entries (empty boxes: +inf), overwritten one by one.
    const std::size_t padded = size_ + kBlock;
    for (auto* plane : {&lo_x_, &lo_y_, &lo_z_}) plane->resize(padded, kFloatInfinity);
    for (auto* plane : {&hi_x_, &hi_y_, &hi_z_}) plane->resize(padded, -kFloatInfinity);
    for (auto* plane : {&centre_x_, &centre_y_, &centre_z_, &min_range_m_})
      plane->resize(padded, 0.0f);
  }
  const std::size_t i = size_++;
  if (skip || kf.cloud.empty()) return;  // stays an empty box
  lo_x_[i] = kf.cloud.box_min().x();
  lo_y_[i] = kf.cloud.box_min().y();
  lo_z_[i] = kf.cloud.box_min().z();
  hi_x_[i] = kf.cloud.box_max().x();
  hi_y_[i] = kf.cloud.box_max().y();
  hi_z_[i] = kf.cloud.box_max().z();
  const Eigen::Vector3d& centre = kf.fov.world_from_camera().translation();
  centre_x_[i] = static_cast<float>(centre.x());
  centre_y_[i] = static_cast<float>(centre.y());
  centre_z_[i] = static_cast<float>(centre.z());
  min_range_m_[i] = static_cast<float>(kf.min_range_m);
}

void KeyframeBounds::lower_bounds_sq(const Eigen::Vector3f& q, std::size_t block,
                                     float* __restrict out) const {
  const std::size_t first = block * kBlock;
  const float* lo_x = lo_x_.data() + first;
  const float* lo_y = lo_y_.data() + first;
  const float* lo_z = lo_z_.data() + first;
  const float* hi_x = hi_x_.data() + first;
  const float* hi_y = hi_y_.data() + first;
  const float* hi_z = hi_z_.data() + first;
  const float* c_x = centre_x_.data() + first;
  const float* c_y = centre_y_.data() + first;
  const float* c_z = centre_z_.data() + first;
  const float* range = min_range_m_.data() + first;
  const float qx = q.x(), qy = q.y(), qz = q.z();
  for (int k = 0; k < kBlock; ++k) {
    // Distance to the box per axis: at most one of the two differences is positive. An
    // empty box (lo +inf, hi -inf) gives +inf.
    const float bx = std::max(std::max(lo_x[k] - qx, qx - hi_x[k]), 0.0f);
    const float by = std::max(std::max(lo_y[k] - qy, qy - hi_y[k]), 0.0f);
    const float bz = std::max(std::max(lo_z[k] - qz, qz - hi_z[k]), 0.0f);
    const float box_sq = bx * bx + by * by + bz * bz;
    // Range shell: no point is nearer q than min_range - |q - centre|. 1e-4 m spare, as the
    // exact test, plus 1e-6 relative for the float rounding of both lengths.
    const float dx = qx - c_x[k], dy = qy - c_y[k], dz = qz - c_z[k];
    const float to_centre = std::sqrt(dx * dx + dy * dy + dz * dz);
    const float shell =
        std::max(range[k] - to_centre - (1e-4f + 1e-6f * (range[k] + to_centre)), 0.0f);
    // 1e-5 relative below both: nanoflann's float distances are within a few ulp of exact.
    out[k] = std::max(box_sq, shell * shell) * (1.0f - 1e-5f);
  }
}

// ---- ObstacleMap --------------------------------------------------------------------

ObstacleMap::ObstacleMap() = default;

void ObstacleMap::reserve(std::size_t max_points, std::size_t max_edge_points,
                          std::size_t max_keyframes, std::size_t kd_leaf_size) {
  own_frame_.cloud.reserve(max_points);
  own_frame_.cloud.set_leaf_size(kd_leaf_size);
  edges_.reserve(max_edge_points);
  edges_.set_leaf_size(kd_leaf_size);
  keyframes_.reserve(max_keyframes);
  keyframe_bounds_.reserve(max_keyframes);
}

void ObstacleMap::reset() {
  current_.reset();
  own_frame_.cloud.clear();
  own_frame_.cloud.build();
  own_frame_.fov = FieldOfView();
  own_frame_.frame_index = -1;
  edges_.clear();
  keyframes_.clear();  // releases the handles (no deallocation of the vector itself)
  keyframe_bounds_.clear();
  blind_ = false;
}

const Keyframe& ObstacleMap::current_frame() const { return current_ ? *current_ : own_frame_; }

bool ObstacleMap::blind() const { return blind_; }

std::size_t ObstacleMap::obstacle_point_count() const {
  const Keyframe& current = current_frame();
  std::size_t n = current.cloud.size();
  for (const auto& kf : keyframes_)
    if (kf.keyframe.get() != &current) n += kf.keyframe->cloud.size();
  return n;
}

std::size_t ObstacleMap::edge_point_count() const { return edges_.size(); }
std::size_t ObstacleMap::keyframe_count() const { return keyframes_.size(); }

void ObstacleMap::build_from_points(const std::vector<Eigen::Vector3d>& obstacle_points,
                                    const std::vector<Eigen::Vector3d>& edge_points, bool blind) {
  reset();
  if (own_frame_.cloud.capacity() < obstacle_points.size())
    own_frame_.cloud.reserve(obstacle_points.size());
  if (edges_.capacity() < edge_points.size()) edges_.reserve(edge_points.size());
  for (const auto& p : obstacle_points) own_frame_.cloud.push_back(p.cast<float>());
  for (const auto& p : edge_points) edges_.push_back(p.cast<float>());
  own_frame_.cloud.build();
  edges_.build();
  blind_ = blind;
}

// ---- FrameCoverage --------------------------------------------------------------------

namespace {
constexpr float kMarginPx = FrameCoverage::kMarginPx;
constexpr float kEmptyBin = std::numeric_limits<float>::infinity();

// nanoflann's L2_Simple_Adaptor::evalMetric, operation for operation (same rounding).
inline float squared_distance(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  float result = 0.0f;
  for (int i = 0; i < 3; ++i) {
    const float diff = a[i] - b[i];
    result += diff * diff;
  }
  return result;
}
}  // namespace

void FrameCoverage::reserve(std::size_t max_points) {
  const std::size_t bins = static_cast<std::size_t>(kGridWidth) * kGridHeight;
  bin_x_.assign(bins, kEmptyBin);
  bin_y_.assign(bins, kEmptyBin);
  bin_z_.assign(bins, kEmptyBin);
  side_.reserve(max_points);
}

void FrameCoverage::build(const Keyframe& frame) {
  frame_ = &frame;
  tree_fallbacks_ = 0;
  side_.clear();
  const FieldOfView& fov = frame.fov;
  const auto& points = frame.cloud.points();
  use_grid_ = !fov.unlimited() && fov.width() > 0 && fov.height() > 0 &&
              points.size() <= side_.capacity() && !bin_x_.empty();
  if (!use_grid_) return;
  rotation_ = fov.camera_from_world().linear().cast<float>();
  translation_ = fov.camera_from_world().translation().cast<float>();
  fx_ = static_cast<float>(fov.fx());
  fy_ = static_cast<float>(fov.fy());
  cx_ = static_cast<float>(fov.cx());
  cy_ = static_cast<float>(fov.cy());
  u_axis_ = {-0.5f, static_cast<float>(fov.width()) - 0.5f,
             kGridWidth / static_cast<float>(fov.width()), kGridWidth};
  v_axis_ = {-0.5f, static_cast<float>(fov.height()) - 0.5f,
             kGridHeight / static_cast<float>(fov.height()), kGridHeight};

  std::fill(bin_x_.begin(), bin_x_.end(), kEmptyBin);
  std::fill(bin_y_.begin(), bin_y_.end(), kEmptyBin);
  std::fill(bin_z_.begin(), bin_z_.end(), kEmptyBin);
  // Each block's bins computed side by side (vectorised), then the points put in place.
  float cam_x[kBlock], cam_y[kBlock], cam_z[kBlock];
  int bins[kBlock], binned[kBlock];
  for (std::size_t begin = 0; begin < points.size(); begin += kBlock) {
    const int count = static_cast<int>(std::min<std::size_t>(kBlock, points.size() - begin));
    to_camera(points.data() + begin, count, cam_x, cam_y, cam_z);
    for (int k = 0; k < count; ++k) {
      // Points behind the camera go to the side list; the floor keeps their arithmetic finite.
      const float z = std::max(cam_z[k], std::numeric_limits<float>::min());
      const float u = fx_ * cam_x[k] / z + cx_, v = fy_ * cam_y[k] / z + cy_;
      binned[k] = (cam_z[k] > 0.0f) & !u_axis_.misses(u, u) & !v_axis_.misses(v, v);
      bins[k] = v_axis_.bin_of(v) * kGridWidth + u_axis_.bin_of(u);
    }
    for (int k = 0; k < count; ++k) {
      const auto i = static_cast<std::uint32_t>(begin) + static_cast<std::uint32_t>(k);
      const auto bin = static_cast<std::size_t>(bins[k]);
      if (binned[k] && bin_x_[bin] == kEmptyBin) {
        bin_x_[bin] = points[i].x();
        bin_y_[bin] = points[i].y();
        bin_z_[bin] = points[i].z();
      } else {
        side_.push_back(i);
      }
    }
  }
}

void FrameCoverage::to_camera(const Eigen::Vector3f* points, int count, float* x, float* y,
                              float* z) const {
  for (int k = 0; k < count; ++k) {
    const Eigen::Vector3f c = rotation_ * points[k] + translation_;
    x[k] = c.x();
    y[k] = c.y();
    z[k] = c.z();
  }
}

bool FrameCoverage::row_has_point_within(const Eigen::Vector3f& p, float radius_sq, int row, int x0,
                                         int x1) const {
  const std::size_t base = static_cast<std::size_t>(row) * kGridWidth;
  const float* xs = bin_x_.data() + base;
  const float* ys = bin_y_.data() + base;
  const float* zs = bin_z_.data() + base;
  const float px = p.x(), py = p.y(), pz = p.z();
  int hit = 0;
  for (int bx = x0; bx <= x1; ++bx) {
    // squared_distance's operations in its order; an empty bin gives +inf.
    const float dx = px - xs[bx], dy = py - ys[bx], dz = pz - zs[bx];
    hit |= dx * dx + dy * dy + dz * dz < radius_sq;
  }
  return hit != 0;
}

// The window of bins the ball of radius r around each point can project into (see the
// header), for up to kBlock points at once: straight-line arithmetic over arrays, so the
// compiler vectorises it (sqrt included: the library is built with -fno-math-errno).
void FrameCoverage::windows(const Eigen::Vector3f* points, int count, float radius,
                            Window* out) const {
  // A slightly larger ball for the window: float distances below radius^2 may belong to
  // points a rounding error beyond the radius.
  const float r = radius * 1.001f + 1e-5f;
  float cam_x[kBlock], cam_y[kBlock], cam_z[kBlock];
  to_camera(points, count, cam_x, cam_y, cam_z);
  float u_lo[kBlock], u_hi[kBlock], v_lo[kBlock], v_hi[kBlock], u_at[kBlock], v_at[kBlock];
  for (int k = 0; k < count; ++k) {
    // Points within 2 r of the camera plane or behind it go to the tree (below); the floor
    // only keeps their unused arithmetic finite (a max, not a branch: it vectorises).
    const float z = std::max(cam_z[k], 3.0f * r);
    const float inv_z = 1.0f / z;
    const float shrink = r * inv_z / (z - r);
    const float half_u = fx_ * shrink * std::sqrt(cam_x[k] * cam_x[k] + z * z) + kMarginPx;
    const float half_v = fy_ * shrink * std::sqrt(cam_y[k] * cam_y[k] + z * z) + kMarginPx;
    const float u = fx_ * cam_x[k] * inv_z + cx_, v = fy_ * cam_y[k] * inv_z + cy_;
    u_lo[k] = u - half_u;
    u_hi[k] = u + half_u;
    v_lo[k] = v - half_v;
    v_hi[k] = v + half_v;
    u_at[k] = u;
    v_at[k] = v;
  }
  // The bins of each window, side by side.
  int x0[kBlock], x1[kBlock], y0[kBlock], y1[kBlock], column[kBlock], row[kBlock], misses[kBlock];
  for (int k = 0; k < count; ++k) {
    misses[k] = u_axis_.misses(u_lo[k], u_hi[k]) | v_axis_.misses(v_lo[k], v_hi[k]);
    x0[k] = u_axis_.bin_of(u_lo[k]);
    x1[k] = u_axis_.bin_of(u_hi[k]);
    y0[k] = v_axis_.bin_of(v_lo[k]);
    y1[k] = v_axis_.bin_of(v_hi[k]);
    column[k] = u_axis_.bin_of(u_at[k]);
    row[k] = v_axis_.bin_of(v_at[k]);
  }
  for (int k = 0; k < count; ++k) {
    Window& w = out[k];
    w.x0 = x0[k];
    w.x1 = x1[k];
    w.y0 = y0[k];
    w.y1 = y1[k];
    w.centre_column = std::clamp(column[k], w.x0, w.x1);
    w.centre_row = std::clamp(row[k], w.y0, w.y1);
    if (!(cam_z[k] > 2.0f * r))
      w.kind = Window::kTree;
    else if (misses[k])
      w.kind = Window::kSideListOnly;
    else
      w.kind = (w.x1 - w.x0 + 1) * (w.y1 - w.y0 + 1) > kMaxBins ? Window::kTree : Window::kBins;
  }
}

bool FrameCoverage::answer(const Eigen::Vector3f& p, float radius, const Window& w) const {
  if (w.kind == Window::kTree) {
    ++tree_fallbacks_;
    return frame_->cloud.any_within(p, radius);
  }
  const float radius_sq = radius * radius;
  if (w.kind == Window::kBins) {
    // p's own bin first, then rows outward from p's own (points on p's ray are the likeliest
    // hits: its own bin answers most of the questions on real frames).
    const auto own = static_cast<std::size_t>(w.centre_row) * kGridWidth +
                     static_cast<std::size_t>(w.centre_column);
    const float dx = p.x() - bin_x_[own], dy = p.y() - bin_y_[own], dz = p.z() - bin_z_[own];
    if (dx * dx + dy * dy + dz * dz < radius_sq) return true;
    if (row_has_point_within(p, radius_sq, w.centre_row, w.x0, w.x1)) return true;
    for (int step = 1; w.centre_row - step >= w.y0 || w.centre_row + step <= w.y1; ++step) {
      if (w.centre_row - step >= w.y0 &&
          row_has_point_within(p, radius_sq, w.centre_row - step, w.x0, w.x1))
        return true;
      if (w.centre_row + step <= w.y1 &&
          row_has_point_within(p, radius_sq, w.centre_row + step, w.x0, w.x1))
        return true;
    }
  }
  const auto& points = frame_->cloud.points();
  for (const std::uint32_t i : side_)
    if (squared_distance(p, points[i]) < radius_sq) return true;
  return false;
}

bool FrameCoverage::any_within(const Eigen::Vector3f& p, float radius) const {
  std::uint8_t covered = 0;
  any_within(&p, 1, radius, &covered);
  return covered != 0;
}

void FrameCoverage::any_within(const Eigen::Vector3f* points, std::size_t n, float radius,
                               std::uint8_t* covered) const {
  if (frame_ == nullptr) {
    std::fill(covered, covered + n, std::uint8_t{0});
    return;
  }
  if (!use_grid_) {
    tree_fallbacks_ += n;
    for (std::size_t i = 0; i < n; ++i) covered[i] = frame_->cloud.any_within(points[i], radius);
    return;
  }
  Window block[kBlock];
  for (std::size_t begin = 0; begin < n; begin += kBlock) {
    const int count = static_cast<int>(std::min<std::size_t>(kBlock, n - begin));
    windows(points + begin, count, radius, block);
    for (int k = 0; k < count; ++k)
      covered[begin + static_cast<std::size_t>(k)] =
          answer(points[begin + static_cast<std::size_t>(k)], radius, block[k]);
  }
}

// ---- ObstacleMapBuilder ---------------------------------------------------------------

ObstacleMapBuilder::ObstacleMapBuilder(const KeyframePolicy& policy,
                                       std::size_t max_points_per_frame,
                                       std::size_t max_edge_points, std::size_t map_pool_capacity,
                                       std::size_t kd_leaf_size)
    : policy_(policy),
      max_points_(max_points_per_frame),
      maps_(map_pool_capacity,
            [&](ObstacleMap& map) {
              // Maps built here always use a keyframe slot as their current frame, except
              // when the keyframe pool runs dry: then own_frame_ needs the full capacity.
              map.reserve(max_points_per_frame, max_edge_points,
                          static_cast<std::size_t>(std::max(policy.max_keyframes, 0)),
                          kd_leaf_size);
            }),
      keyframe_pool_(3 * static_cast<std::size_t>(std::max(policy.max_keyframes, 0)) +
                         3 * map_pool_capacity + 4,
                     [&](Keyframe& kf) {
                       kf.cloud.reserve(max_points_per_frame);
                       kf.cloud.set_leaf_size(kd_leaf_size);
                       kf.removed.reserve(max_points_per_frame);
                     }) {
  keyframes_.reserve(static_cast<std::size_t>(std::max(policy.max_keyframes, 0)) + 1);
  coverage_.reserve(max_points_per_frame);
  covered_.reserve(max_points_per_frame);
}

Handle<ObstacleMap> ObstacleMapBuilder::build(const FrameCloud& frame) {
  const std::int64_t frame_index = stats_.frames++;
  auto map_slot = maps_.acquire();
  if (!map_slot) {
    ++stats_.map_pool_exhausted;
    return {};
  }
  ObstacleMap& map = *map_slot.value;
  map.reset();

  // The current frame lives in a keyframe slot (so it can become a keyframe by a handle
  // copy); when none is free it goes into the map's own frame and is not a keyframe.
  auto current_slot = keyframe_pool_.acquire();
  Keyframe& current = current_slot ? *current_slot.value : map.own_frame_;
  if (!current_slot) ++stats_.keyframe_pool_exhausted;
  current.cloud.clear();
  current.cloud.append(frame.obstacle_points, frame.obstacle_count);
  current.cloud.build();
  current.fov = frame.fov;
  current.vehicle_position_m = frame.vehicle_position_m;
  current.frame_index = frame_index;
  current.shares_tree = false;
  current.removed.clear();
  current.min_range_m = min_range(current);
  stats_.points_dropped += static_cast<std::int64_t>(current.cloud.dropped());

  map.edges_.append(frame.edge_points, frame.edge_count);
  map.edges_.build();
  stats_.points_dropped += static_cast<std::int64_t>(map.edges_.dropped());
  map.blind_ = frame.blind;

  if (current_slot) {
    if (policy_.enabled && policy_.max_keyframes > 0 && !frame.blind && !current.cloud.empty())
      update_keyframes(current_slot.handle, frame);
    map.current_ = std::move(current_slot.handle);
  }
  if (policy_.enabled) {
    const Keyframe* current_frame = &map.current_frame();
    for (const auto& kf : keyframes_) {
      map.keyframes_.push_back(kf);
      map.keyframe_bounds_.push_back(*kf.keyframe, kf.keyframe.get() == current_frame);
    }
  }
  return std::move(map_slot.handle);
}

double ObstacleMapBuilder::min_range(const Keyframe& kf) {
  // In float (a loop that vectorises): its error, ~1e-6 m at 20 m, is far inside the 1e-4 m
  // the query's range-shell cull leaves for rounding.
  const Eigen::Vector3f centre = kf.fov.world_from_camera().translation().cast<float>();
  float nearest_sq = std::numeric_limits<float>::infinity();
  for (const auto& p : kf.cloud.points())
    nearest_sq = std::min(nearest_sq, (p - centre).squaredNorm());
  return std::sqrt(static_cast<double>(nearest_sq));
}

bool ObstacleMapBuilder::wholly_behind(const Keyframe& kf, const Eigen::Vector3d& position,
                                       const Eigen::Vector3d& forward) {
  if (kf.cloud.empty()) return true;
  // Every point is behind when every corner of the bounding box is (a conservative test:
  // a keyframe is kept a little longer rather than dropped while still beside us).
  const Eigen::Vector3d lo = kf.cloud.box_min().cast<double>(),
                        hi = kf.cloud.box_max().cast<double>();
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d c((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(),
                            (corner & 4) ? hi.z() : lo.z());
    if ((c - position).dot(forward) >= 0.0) return false;
  }
  return true;
}

void ObstacleMapBuilder::update_keyframes(const Handle<Keyframe>& current,
                                          const FrameCloud& frame) {
  const Keyframe& now = *current;
  // 1. Keyframes wholly behind the vehicle are of no further use.
  auto behind = [&](const KeyframeRef& kf) {
    return wholly_behind(*kf.keyframe, frame.vehicle_position_m, frame.vehicle_forward);
  };
  const auto kept_end = std::remove_if(keyframes_.begin(), keyframes_.end(), behind);
  stats_.keyframes_dropped_behind += keyframes_.end() - kept_end;
  keyframes_.erase(kept_end, keyframes_.end());

  if (keyframes_.empty()) {
    keyframes_.push_back({current, current});
    ++stats_.keyframes_created;
    return;
  }
  // 2. Does the current frame differ enough from the last keyframe? Count the last
  //    keyframe's points farther than th_dist from every current point (stop at th_count).
  const Keyframe& last = *keyframes_.back().keyframe;
  const float th = static_cast<float>(policy_.th_dist_m);
  // One coverage answer per point, kept for the pruning below (the count does not stop at
  // th_count: pruning, which follows whenever it is reached, needs every answer anyway).
  if (policy_.coverage_by_projection) coverage_.build(now);
  const auto& last_points = last.cloud.points();
  covered_.resize(last_points.size());  // reserved to max_points: no allocation
  if (policy_.coverage_by_projection) {
    coverage_.any_within(last_points.data(), last_points.size(), th, covered_.data());
  } else {
    for (std::size_t i = 0; i < last_points.size(); ++i)
      covered_[i] = now.cloud.any_within(last_points[i], th);
  }
  int differing = 0;
  for (const std::uint8_t near : covered_) differing += !near;
  if (differing < policy_.th_count) return;

  // 3. New keyframe. Prune the previous one: a new slot with its points that the current
  //    frame does not already cover (the old slot stays intact for older snapshots).
  auto pruned = keyframe_pool_.acquire();
  if (!pruned) {
    ++stats_.keyframe_pool_exhausted;
    return;  // no room for the new version: skip this keyframe step altogether
  }
  Keyframe& copy = *pruned.value;
  copy.cloud.clear();
  for (std::size_t i = 0; i < last_points.size(); ++i)
    if (!covered_[i]) copy.cloud.push_back(last_points[i]);
  const std::size_t removed = last_points.size() - copy.cloud.size();
  // The pruned version keeps searching the last keyframe's tree and skips the removed
  // points (a tree build is a large share of the keyframe step; the skipped points cost
  // the queries little: docs/perception.md). Only a last keyframe
  // that itself borrows a tree (rare: the last keyframe is normally the previous current
  // frame, never pruned yet) gets a tree of its own, so masks never stack.
  copy.shares_tree = !last.shares_tree;
  copy.removed.clear();
  Handle<Keyframe> tree = pruned.handle;
  if (copy.shares_tree) {
    copy.removed.assign(covered_.begin(), covered_.end());  // within the reserved capacity
    tree = keyframes_.back().tree;
    ++stats_.keyframes_pruned_shared;
  } else {
    copy.cloud.build();
  }
  copy.fov = last.fov;
  copy.min_range_m = min_range(copy);
  copy.vehicle_position_m = last.vehicle_position_m;
  copy.frame_index = last.frame_index;
  stats_.keyframe_points_pruned += static_cast<std::int64_t>(removed);
  ++stats_.keyframes_pruned;
  if (copy.cloud.empty()) {
    keyframes_.pop_back();
    ++stats_.keyframes_dropped_empty;
  } else {
    keyframes_.back() = {std::move(pruned.handle), std::move(tree)};
  }
  if (keyframes_.size() >= static_cast<std::size_t>(policy_.max_keyframes)) {
    keyframes_.erase(keyframes_.begin());
    ++stats_.keyframes_dropped_oldest;
  }
  keyframes_.push_back({current, current});
  ++stats_.keyframes_created;
}

}  // namespace kestrel::models
