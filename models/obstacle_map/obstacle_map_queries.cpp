// ObstacleMap's queries (the MPC side): nearest obstacles, nearest edge, nearest distance
// (unbounded and within a limit).
// Kept apart from obstacle_map.cpp (the perception side: building, keyframes, coverage).
#include <algorithm>
#include <cmath>
#include <limits>

#include "models/obstacle_map/obstacle_map.hpp"

namespace kestrel::models {
namespace {

constexpr float kInfinity = std::numeric_limits<float>::infinity();

// The m nearest points over several trees: a nanoflann result set that copies the point
// out of whichever tree is being searched, so one shared "worst distance" prunes every
// tree after the first.
class NearestSet {
 public:
  explicit NearestSet(int capacity) : capacity_(capacity) {}
  // The tree searched next; `removed` (may be null) marks its points to skip.
  void set_source(const PointCloudTree* tree, const std::uint8_t* removed = nullptr) {
    source_ = tree;
    removed_ = removed;
  }
  bool full() const { return count_ == capacity_; }
  int size() const { return count_; }
  float worstDist() const { return full() ? distance_sq_[capacity_ - 1] : kInfinity; }
  bool addPoint(float distance_sq, std::uint32_t index) {
    if (removed_ != nullptr && removed_[index]) return true;
    int i = std::min(count_, capacity_ - 1);
    if (count_ == capacity_ && distance_sq >= distance_sq_[i]) return true;
    while (i > 0 && distance_sq_[i - 1] > distance_sq) {
      distance_sq_[i] = distance_sq_[i - 1];
      points_[i] = points_[i - 1];
      --i;
    }
    distance_sq_[i] = distance_sq;
    points_[i] = source_->point(index);
    if (count_ < capacity_) ++count_;
    return true;
  }
  float distance_sq(int i) const { return distance_sq_[i]; }
  const Eigen::Vector3f& point(int i) const { return points_[i]; }

 private:
  int capacity_;
  int count_ = 0;
  const PointCloudTree* source_ = nullptr;
  const std::uint8_t* removed_ = nullptr;
  float distance_sq_[ObstacleMap::kMaxNearest];
  Eigen::Vector3f points_[ObstacleMap::kMaxNearest];
};

// The nearest point over several trees, searched only within a cap: nanoflann's worst
// distance is min(best so far, cap), so in free space nearly every subtree is pruned at
// once. Same acceptance as NearestSet with capacity 1 (a point replaces the best when
// strictly nearer), so below the cap it finds the same distance.
class NearestWithin {
 public:
  void set_source(const std::uint8_t* removed) { removed_ = removed; }
  void set_cap(float cap_sq) { cap_sq_ = cap_sq; }
  bool full() const { return true; }  // the cap stands in for a found point
  float worstDist() const { return std::min(best_sq_, cap_sq_); }
  float best_sq() const { return best_sq_; }  // +inf when nothing below a cap was found
  bool addPoint(float distance_sq, std::uint32_t index) {
    if (removed_ != nullptr && removed_[index]) return true;
    if (distance_sq < best_sq_) best_sq_ = distance_sq;
    return true;
  }

 private:
  float best_sq_ = kInfinity;
  float cap_sq_ = kInfinity;
  const std::uint8_t* removed_ = nullptr;
};

// The searches of nearest_distance_within run capped a little above the squared limit:
// float rounding in nanoflann's cell distances (a few ulp, ~1e-6 relative) then never
// prunes a cell holding a point below the limit.
constexpr double kCapSlack = 1e-3;

float capped_sq(double distance_m) {
  const double sq = distance_m * distance_m * (1.0 + kCapSlack);
  return sq >= static_cast<double>(std::numeric_limits<float>::max()) ? kInfinity : static_cast<float>(sq);
}

}  // namespace

int ObstacleMap::nearest_obstacles(const Eigen::Vector3d& p, int m, Eigen::Vector3d* points,
                                   double* distances_m) const {
  m = std::clamp(m, 0, kMaxNearest);
  if (m == 0) return 0;
  const Eigen::Vector3f q = p.cast<float>();
  NearestSet nearest(m);
  const Keyframe& current = current_frame();
  nearest.set_source(&current.cloud);
  current.cloud.search(nearest, q);

  if (!keyframes_.empty()) {
    const double margin = current.fov.inside_margin(p);
    const bool outside_view = margin < 0.0;
    const bool view_edge_nearer =
        !nearest.full() || static_cast<double>(nearest.worstDist()) > margin * margin;
    if (outside_view || view_edge_nearer) {
      for (auto it = keyframes_.rbegin(); it != keyframes_.rend(); ++it) {  // newest first
        const Keyframe& kf = *it->keyframe;
        if (&kf == &current) continue;
        if (nearest.full()) {
          // Skip a keyframe that cannot hold a nearer point: its points lie in its bounding
          // box, in its own view frustum (a point outside a convex frustum is at least its
          // largest plane violation, -inside_margin, away from it) and no nearer to its
          // camera centre than min_range_m (triangle inequality; 1e-4 m spare for rounding).
          const double worst = static_cast<double>(nearest.worstDist());
          if (kf.cloud.box_distance_sq(q) >= nearest.worstDist()) continue;
          const double shell = kf.min_range_m - (p - kf.fov.world_from_camera().translation()).norm() - 1e-4;
          if (shell > 0.0 && shell * shell >= worst) continue;
          const double kf_margin = kf.fov.inside_margin(p);
          if (kf_margin < 0.0 && kf_margin * kf_margin >= worst) continue;
        }
        const PointCloudTree& tree = it->tree->cloud;
        nearest.set_source(&tree, kf.shares_tree ? kf.removed.data() : nullptr);
        tree.search(nearest, q);
      }
    }
  }
  const int found = nearest.size();
  for (int i = 0; i < found; ++i) {
    if (points) points[i] = nearest.point(i).cast<double>();
    if (distances_m) distances_m[i] = std::sqrt(static_cast<double>(nearest.distance_sq(i)));
  }
  return found;
}

double ObstacleMap::nearest_distance_within(const Eigen::Vector3d& p, double limit_m) const {
  if (!(limit_m > 0.0)) return std::numeric_limits<double>::infinity();
  const Eigen::Vector3f q = p.cast<float>();
  NearestWithin nearest;
  const Keyframe& current = current_frame();
  // nearest_obstacles (m = 1) searches the keyframes when p is outside the view or the
  // current frame's nearest is farther than the view margin (or absent). Capping the
  // current frame's search above max(limit, margin) keeps that decision exact: a nearest
  // within the margin is found exactly, and finding none means it is beyond the margin.
  double margin = -1.0;
  if (!keyframes_.empty()) margin = current.fov.inside_margin(p);
  nearest.set_cap(capped_sq(std::max(limit_m, margin)));
  nearest.set_source(nullptr);
  current.cloud.search(nearest, q);

  if (!keyframes_.empty()) {
    const bool outside_view = margin < 0.0;
    // As !nearest.full() there: none found (under an infinite cap only when empty).
    const bool view_edge_nearer =
        nearest.best_sq() == kInfinity || static_cast<double>(nearest.best_sq()) > margin * margin;
    if (outside_view || view_edge_nearer) {
      nearest.set_cap(capped_sq(limit_m));
      for (auto it = keyframes_.rbegin(); it != keyframes_.rend(); ++it) {  // newest first
        const Keyframe& kf = *it->keyframe;
        if (&kf == &current) continue;
        // The culls of nearest_obstacles with the capped worst distance (still an upper
        // bound on anything this query keeps).
        const float worst_f = nearest.worstDist();
        const double worst = static_cast<double>(worst_f);
        if (kf.cloud.box_distance_sq(q) >= worst_f) continue;
        const double shell = kf.min_range_m - (p - kf.fov.world_from_camera().translation()).norm() - 1e-4;
        if (shell > 0.0 && shell * shell >= worst) continue;
        const double kf_margin = kf.fov.inside_margin(p);
        if (kf_margin < 0.0 && kf_margin * kf_margin >= worst) continue;
        const PointCloudTree& tree = it->tree->cloud;
        nearest.set_source(kf.shares_tree ? kf.removed.data() : nullptr);
        tree.search(nearest, q);
      }
    }
  }
  const double distance = std::sqrt(static_cast<double>(nearest.best_sq()));
  return distance < limit_m ? distance : std::numeric_limits<double>::infinity();
}

bool ObstacleMap::nearest_edge(const Eigen::Vector3d& p, Eigen::Vector3d* edge_point,
                               double* distance_m) const {
  std::uint32_t index = 0;
  float distance_sq = 0.0f;
  if (edges_.knn(p.cast<float>(), 1, &index, &distance_sq) != 1) return false;
  if (edge_point) *edge_point = edges_.point(index).cast<double>();
  if (distance_m) *distance_m = std::sqrt(static_cast<double>(distance_sq));
  return true;
}

double ObstacleMap::nearest_distance(const Eigen::Vector3d& p) const {
  double distance = std::numeric_limits<double>::infinity();
  nearest_obstacles(p, 1, nullptr, &distance);
  return distance;
}

}  // namespace kestrel::models
