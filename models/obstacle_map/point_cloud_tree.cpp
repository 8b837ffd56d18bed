#include "models/obstacle_map/point_cloud_tree.hpp"

#include <algorithm>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "executive/base/prefault.hpp"

namespace kestrel::models {
namespace {

// Reserves n elements of v and writes each once (its pages backed first), leaving v empty:
// later growth within n neither allocates nor faults a page in.
template <class T>
void reserve_written(std::vector<T>& v, std::size_t n, const std::type_identity_t<T>& fill) {
  v.reserve(n);
  populate_pages(v.data(), n * sizeof(T));
  v.assign(n, fill);
  v.clear();
}

// "Is there any point within r?": the search stops at the first hit.
class AnyWithinResult {
 public:
  explicit AnyWithinResult(float radius_sq) : radius_sq_(radius_sq) {}
  bool full() const { return true; }
  bool addPoint(float distance_sq, std::uint32_t) {
    if (distance_sq <= radius_sq_) {
      found_ = true;
      return false;  // stop the search
    }
    return true;
  }
  float worstDist() const { return radius_sq_; }
  bool found() const { return found_; }

 private:
  float radius_sq_;
  bool found_ = false;
};

}  // namespace

PointCloudTree::PointCloudTree()
    : index_(
          3, *this,
          nanoflann::KDTreeSingleIndexAdaptorParams(
              kDefaultLeafSize, nanoflann::KDTreeSingleIndexAdaptorFlags::SkipInitialBuildIndex)) {}

void PointCloudTree::set_leaf_size(std::size_t points) {
  if (points == 0)
    throw std::invalid_argument("PointCloudTree: the KD-tree leaf size must be at least 1 point");
  index_.m_leaf_max_size = points;  // nanoflann reads it at the next buildIndex()
}

void PointCloudTree::reserve(std::size_t capacity) {
  // Every page backed and written once here, at configure time, so that step() never
  // takes a first-touch page fault (the kernel handing out a page is the latency the
  // real-time rule is about), although a flight fills only some of the ~320 keyframe slots.
  // nanoflann's index array likewise (buildIndex() resizes it within this capacity).
  if (capacity <= points_.capacity()) return;
  reserve_written(points_, capacity, Eigen::Vector3f::Zero());
  reserve_written(index_.vAcc, capacity, 0);
}

void PointCloudTree::clear() {
  points_.clear();
  dropped_ = 0;
  built_size_ = 0;
  box_min_.setConstant(std::numeric_limits<float>::max());
  box_max_.setConstant(std::numeric_limits<float>::lowest());
}

void PointCloudTree::append(const Eigen::Vector3f* points, std::size_t n) {
  const std::size_t room = points_.capacity() - points_.size();
  const std::size_t taken = std::min(n, room);
  dropped_ += n - taken;
  points_.insert(points_.end(), points, points + taken);  // within the capacity: no allocation
  // The same running minimum / maximum as push_back, point by point in the same order.
  Eigen::Vector3f lo = box_min_, hi = box_max_;
  for (std::size_t i = 0; i < taken; ++i) {
    lo = lo.cwiseMin(points[i]);
    hi = hi.cwiseMax(points[i]);
  }
  box_min_ = lo;
  box_max_ = hi;
}

void PointCloudTree::build() {
  index_.buildIndex();
  built_size_ = points_.size();
}

float PointCloudTree::box_distance_sq(const Eigen::Vector3f& q) const {
  if (points_.empty()) return std::numeric_limits<float>::infinity();
  const Eigen::Vector3f below = (box_min_ - q).cwiseMax(0.0f);
  const Eigen::Vector3f above = (q - box_max_).cwiseMax(0.0f);
  return (below + above).squaredNorm();
}

std::size_t PointCloudTree::index_memory_bytes() const {
  Index& index = const_cast<Index&>(index_);  // nanoflann 1.4 takes a non-const reference
  return index.usedMemory(index);
}

int PointCloudTree::knn(const Eigen::Vector3f& q, int k, std::uint32_t* indices,
                        float* distances_sq) const {
  if (built_size_ == 0 || k <= 0) return 0;
  nanoflann::KNNResultSet<float, std::uint32_t, std::uint32_t> result(
      static_cast<std::uint32_t>(k));
  result.init(indices, distances_sq);
  search(result, q);
  return static_cast<int>(result.size());
}

bool PointCloudTree::any_within(const Eigen::Vector3f& q, float radius) const {
  AnyWithinResult result(radius * radius);
  search(result, q);
  return result.found();
}

}  // namespace kestrel::models
