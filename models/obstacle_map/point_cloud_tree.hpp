#pragma once
// PointCloudTree: a fixed-capacity array of world points (float) with a nanoflann KD-tree
// over it. One per frame cloud (obstacle points, edge points, a keyframe's points).
//
// Lifecycle: reserve(n) once (configure time), then per frame clear(), push_back()...,
// build(); after build() the tree is read-only and every query is const, allocation-free
// and safe from several threads at once (nanoflann's search uses only locals).
//
// Allocation: push_back() never allocates (points beyond the reserved capacity are dropped
// and counted). build() calls nanoflann's buildIndex(), which frees and re-allocates its
// node pool (malloc'd blocks of 8 KiB, nanoflann::PooledAllocator) — a few blocks for a
// 64x48 frame; docs/perception.md quotes the measured size. Its index array is pre-sized
// by reserve(), so that one does not grow. We accept these allocations (nanoflann offers
// no allocator hook in 1.4); everything else on the frame path is preallocated.
#include <nanoflann.hpp>

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace kestrel::models {

class PointCloudTree {
 public:
  // Points per KD-tree leaf unless set_leaf_size() says otherwise (perception.yaml
  // kd_tree_leaf_size; docs/perception.md, "Leaf size", for how it was chosen).
  static constexpr std::size_t kDefaultLeafSize = 48;

  PointCloudTree();
  PointCloudTree(const PointCloudTree&) = delete;  // the index refers to this object
  PointCloudTree& operator=(const PointCloudTree&) = delete;

  // Preallocates room for `capacity` points (and nanoflann's index array) and writes it
  // once, so that filling it later takes no page fault. Configure time.
  void reserve(std::size_t capacity);
  std::size_t capacity() const { return points_.capacity(); }
  // Leaf size of the next build() (>= 1, else std::invalid_argument). Configure time. It
  // shapes the tree only: every query answers the same (ties included, see ObstacleMap).
  void set_leaf_size(std::size_t points);
  std::size_t leaf_size() const { return index_.m_leaf_max_size; }

  void clear();
  // Appends a point; false (and counted) when the reserved capacity is full.
  bool push_back(const Eigen::Vector3f& p) {
    if (points_.size() == points_.capacity()) {
      ++dropped_;
      return false;
    }
    points_.push_back(p);
    box_min_ = box_min_.cwiseMin(p);
    box_max_ = box_max_.cwiseMax(p);
    return true;
  }
  // push_back for each of n points in order (those beyond the capacity dropped and counted).
  void append(const Eigen::Vector3f* points, std::size_t n);
  // Builds the KD-tree over the current points (see the allocation note above).
  void build();

  std::size_t size() const { return points_.size(); }
  bool empty() const { return points_.empty(); }
  const Eigen::Vector3f& point(std::size_t i) const { return points_[i]; }
  const std::vector<Eigen::Vector3f>& points() const { return points_; }
  std::size_t dropped() const { return dropped_; }
  // Axis-aligned bounds of the points (valid when !empty()).
  const Eigen::Vector3f& box_min() const { return box_min_; }
  const Eigen::Vector3f& box_max() const { return box_max_; }
  // Squared distance from q to the bounding box (0 inside); +inf when empty.
  float box_distance_sq(const Eigen::Vector3f& q) const;
  // Bytes held by nanoflann's node pool after the last build (for the docs).
  std::size_t index_memory_bytes() const;

  // Runs a nanoflann result set (KNNResultSet or our own) over the tree.
  template <typename ResultSet>
  void search(ResultSet& result, const Eigen::Vector3f& q) const {
    if (built_size_ == 0) return;
    index_.findNeighbors(result, q.data(), nanoflann::SearchParams());
  }
  // The k (<= size) nearest points: indices and squared distances, nearest first.
  int knn(const Eigen::Vector3f& q, int k, std::uint32_t* indices, float* distances_sq) const;
  // True when some point lies within `radius` of q (stops at the first one found).
  bool any_within(const Eigen::Vector3f& q, float radius) const;

  // nanoflann dataset adaptor interface.
  std::size_t kdtree_get_point_count() const { return points_.size(); }
  float kdtree_get_pt(std::size_t i, std::size_t dim) const {
    return points_[i][static_cast<int>(dim)];
  }
  template <typename BoundingBox>
  bool kdtree_get_bbox(BoundingBox& bb) const {
    for (int d = 0; d < 3; ++d) {
      bb[d].low = box_min_[d];
      bb[d].high = box_max_[d];
    }
    return true;
  }

 private:
  using Index =
      nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, PointCloudTree>,
                                          PointCloudTree, 3, std::uint32_t>;
  std::vector<Eigen::Vector3f> points_;
  Eigen::Vector3f box_min_ = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f box_max_ = Eigen::Vector3f::Constant(std::numeric_limits<float>::lowest());
  std::size_t dropped_ = 0;
  std::size_t built_size_ = 0;  // points covered by the index (0: not built / empty)
  Index index_;
};

}  // namespace kestrel::models
