// ObstacleMap's queries (the MPC side): nearest obstacles, nearest edge, nearest distance
// (unbounded and within a limit).
// Kept apart from obstacle_map.cpp (the perception side: building, keyframes, coverage).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "models/obstacle_map/obstacle_map.hpp"

namespace kestrel::models {
namespace {

constexpr float kInfinity = std::numeric_limits<float>::infinity();

// The m nearest points over several trees: a nanoflann result set that copies the point
// out of whichever tree is being searched, so one shared "worst distance" prunes every
// tree after the first.
// Points at the same distance are ordered by their coordinates (x, then y, then z), so the
// answer is the m smallest by (distance, x, y, z) whatever the trees' layout: their leaf
// size, the order their points came in, a pruned keyframe searching its predecessor's tree
// with a removed mask or a tree of its own. Mirror-symmetric obstacles put points at
// exactly equal distances, and which of them a search met first must not decide the answer.
// For that, nanoflann is told a worst distance one float step above the real one: it only
// offers points strictly nearer than worstDist() and skips cells farther than it, so
// points AT the worst distance are offered too and addPoint() decides.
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
  // The m-th distance found so far (+inf until m are found).
  float worst_sq() const { return full() ? distance_sq_[capacity_ - 1] : kInfinity; }
  float worstDist() const { return search_bound_sq_; }  // asked at every node: kept, not computed
  bool addPoint(float distance_sq, std::uint32_t index) {
    if (removed_ != nullptr && removed_[index]) return true;
    const Eigen::Vector3f& point = source_->point(index);
    int i = std::min(count_, capacity_ - 1);
    if (count_ == capacity_ && !before(distance_sq, point, i)) return true;
    while (i > 0 && before(distance_sq, point, i - 1)) {
      distance_sq_[i] = distance_sq_[i - 1];
      points_[i] = points_[i - 1];
      --i;
    }
    distance_sq_[i] = distance_sq;
    points_[i] = point;
    if (count_ < capacity_) ++count_;
    if (full()) search_bound_sq_ = next_up(distance_sq_[capacity_ - 1]);
    return true;
  }
  float distance_sq(int i) const { return distance_sq_[i]; }
  const Eigen::Vector3f& point(int i) const { return points_[i]; }

 private:
  // The next float above a squared distance (>= 0; +inf stays +inf): one more in the bits.
  static float next_up(float x) {
    if (x == kInfinity) return x;
    std::uint32_t bits;
    std::memcpy(&bits, &x, sizeof bits);
    ++bits;
    std::memcpy(&x, &bits, sizeof x);
    return x;
  }

  // (distance_sq, point) comes strictly before entry i.
  bool before(float distance_sq, const Eigen::Vector3f& point, int i) const {
    if (distance_sq != distance_sq_[i]) return distance_sq < distance_sq_[i];
    const Eigen::Vector3f& other = points_[i];
    if (point.x() != other.x()) return point.x() < other.x();
    if (point.y() != other.y()) return point.y() < other.y();
    return point.z() < other.z();
  }

  int capacity_;
  int count_ = 0;
  const PointCloudTree* source_ = nullptr;
  const std::uint8_t* removed_ = nullptr;
  float search_bound_sq_ = kInfinity;  // next_up(worst_sq()) once full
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

// True when keyframe kf cannot hold a point nearer to p (q: p as float) than
// sqrt(worst_sq): its points lie in its bounding box, in its own view frustum (a point
// outside a convex frustum is at least its largest plane violation, -inside_margin, away
// from it) and no nearer to its camera centre than min_range_m (triangle inequality;
// 1e-4 m spare for rounding). The keyframe cull of both nearest searches below.
bool cannot_hold_nearer(const Keyframe& kf, const Eigen::Vector3d& p, const Eigen::Vector3f& q,
                        float worst_sq) {
  const double worst = static_cast<double>(worst_sq);
  if (kf.cloud.box_distance_sq(q) >= worst_sq) return true;
  const double shell =
      kf.min_range_m - (p - kf.fov.world_from_camera().translation()).norm() - 1e-4;
  if (shell > 0.0 && shell * shell >= worst) return true;
  const double kf_margin = kf.fov.inside_margin(p);
  return kf_margin < 0.0 && kf_margin * kf_margin >= worst;
}

// The searches of nearest_distance_within run capped a little above the squared limit:
// float rounding in nanoflann's cell distances (a few ulp, ~1e-6 relative) then never
// prunes a cell holding a point below the limit.
constexpr double kCapSlack = 1e-3;

float capped_sq(double distance_m) {
  const double sq = distance_m * distance_m * (1.0 + kCapSlack);
  return sq >= static_cast<double>(std::numeric_limits<float>::max()) ? kInfinity
                                                                      : static_cast<float>(sq);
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
        !nearest.full() || static_cast<double>(nearest.worst_sq()) > margin * margin;
    if (outside_view || view_edge_nearer) {
      for_each_keyframe_newest_first(q, [&](std::size_t k, float bound_sq) {
        // worstDist(): one float step above the m-th distance, so a keyframe that may hold a
        // point at exactly that distance (a tie) is still searched. +inf until m are found:
        // then only the current frame's own entry and empty keyframes (bound +inf, see
        // KeyframeBounds) are passed over.
        if (bound_sq >= nearest.worstDist()) return;
        const Keyframe& kf = *keyframes_[k].keyframe;
        if (nearest.full() && cannot_hold_nearer(kf, p, q, nearest.worstDist())) return;
        const PointCloudTree& tree = keyframes_[k].tree->cloud;
        nearest.set_source(&tree, kf.shares_tree ? kf.removed.data() : nullptr);
        tree.search(nearest, q);
      });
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
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (!(limit_m > 0.0)) return kInf;
  const Eigen::Vector3f q = p.cast<float>();
  const Keyframe& current = current_frame();
  const float cap_sq = capped_sq(limit_m);
  auto within_limit = [limit_m](float distance_sq) {
    const double d = std::sqrt(static_cast<double>(distance_sq));
    return d < limit_m ? d : kInf;
  };
  // The nearest current point, searched up to `cap` (+inf: none below it).
  auto current_nearest_sq = [&](float cap) {
    NearestWithin nearest;
    nearest.set_cap(cap);
    current.cloud.search(nearest, q);
    return nearest.best_sq();
  };
  // The nearest keyframe point below `bound_sq` (+inf: none), culled as in
  // nearest_obstacles against the capped worst distance (still an upper bound on anything
  // this query keeps).
  auto keyframes_nearest_sq = [&](float bound_sq) {
    NearestWithin nearest;
    nearest.set_cap(bound_sq);
    for_each_keyframe_newest_first(q, [&](std::size_t k, float keyframe_bound_sq) {
      if (keyframe_bound_sq >= nearest.worstDist()) return;  // also the current frame's entry
      const Keyframe& kf = *keyframes_[k].keyframe;
      if (cannot_hold_nearer(kf, p, q, nearest.worstDist())) return;
      nearest.set_source(kf.shares_tree ? kf.removed.data() : nullptr);
      keyframes_[k].tree->cloud.search(nearest, q);
    });
    return nearest.best_sq();
  };

  const float c = current_nearest_sq(cap_sq);
  if (keyframes_.empty()) return within_limit(c);
  // nearest_obstacles (m = 1) adds the keyframes when p is outside the view or the current
  // nearest c is farther than the view margin (or there is none); its answer is then the
  // minimum over both, otherwise c.
  const double margin = current.fov.inside_margin(p);
  const bool outside_view = margin < 0.0;
  if (c != kInfinity) {  // c exact
    if (!outside_view && static_cast<double>(c) <= margin * margin) return within_limit(c);
    return within_limit(std::min(c, keyframes_nearest_sq(std::min(c, cap_sq))));
  }
  // No current point below the cap: c > margin when the margin is below the cap too, and
  // then the answer is the keyframes' (below the cap) or beyond the limit.
  if (outside_view || margin * margin < static_cast<double>(cap_sq))
    return within_limit(keyframes_nearest_sq(cap_sq));
  // The margin is wider than the cap: whether the keyframes count depends on a current
  // nearest within the margin (then the answer is that one, beyond the limit). One more
  // search of the current frame, up to the margin, tells (cheaper than the keyframes).
  const float c_margin = current_nearest_sq(capped_sq(margin));
  if (c_margin != kInfinity && static_cast<double>(c_margin) <= margin * margin) return kInf;
  return within_limit(keyframes_nearest_sq(cap_sq));
}

bool ObstacleMap::nearest_edge(const Eigen::Vector3d& p, Eigen::Vector3d* edge_point,
                               double* distance_m) const {
  NearestSet nearest(1);  // ties ordered as in nearest_obstacles
  nearest.set_source(&edges_);
  edges_.search(nearest, p.cast<float>());
  if (nearest.size() != 1) return false;
  if (edge_point) *edge_point = nearest.point(0).cast<double>();
  if (distance_m) *distance_m = std::sqrt(static_cast<double>(nearest.distance_sq(0)));
  return true;
}

double ObstacleMap::nearest_distance(const Eigen::Vector3d& p) const {
  double distance = std::numeric_limits<double>::infinity();
  nearest_obstacles(p, 1, nullptr, &distance);
  return distance;
}

}  // namespace kestrel::models
