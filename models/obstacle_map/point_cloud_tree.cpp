#include "models/obstacle_map/point_cloud_tree.hpp"

#include <algorithm>

namespace kestrel::models {
namespace {

constexpr std::size_t kLeafMaxSize = 24;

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
    : index_(3, *this,
             nanoflann::KDTreeSingleIndexAdaptorParams(
                 kLeafMaxSize, nanoflann::KDTreeSingleIndexAdaptorFlags::SkipInitialBuildIndex)) {}

void PointCloudTree::reserve(std::size_t capacity) {
  // Build once over `capacity` dummy points so nanoflann's index array reaches its final
  // size now; later builds over fewer points only shrink it (no reallocation).
  points_.assign(capacity, Eigen::Vector3f::Zero());
  box_min_.setZero();
  box_max_.setZero();
  if (capacity > 0) index_.buildIndex();
  clear();
  index_.buildIndex();  // empty: frees the node pool
  built_size_ = 0;
}

void PointCloudTree::clear() {
  points_.clear();
  dropped_ = 0;
  built_size_ = 0;
  box_min_.setConstant(std::numeric_limits<float>::max());
  box_max_.setConstant(std::numeric_limits<float>::lowest());
}

bool PointCloudTree::push_back(const Eigen::Vector3f& p) {
  if (points_.size() == points_.capacity()) {
    ++dropped_;
    return false;
  }
  points_.push_back(p);
  box_min_ = box_min_.cwiseMin(p);
  box_max_ = box_max_.cwiseMax(p);
  return true;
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
  nanoflann::KNNResultSet<float, std::uint32_t, std::uint32_t> result(static_cast<std::uint32_t>(k));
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
