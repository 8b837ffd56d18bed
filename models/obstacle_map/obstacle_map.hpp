#pragma once
// PLACEHOLDER INTERFACE — the perception issue owns this file and may extend it; the
// query functions below are the contract the MPC relies on and must stay.
//
// The dual KD-tree obstacle map (paper section IV): an Obstacle KD-tree of world points
// from the current depth frame and its keyframes, an Edge KD-tree of points on the
// dilated obstacle borders, and a blind flag. Perception builds it into a pool slot; the
// MPC queries it through a Handle. Queries are const, allocation-free and safe from
// several reader threads at once.
#include <Eigen/Core>
#include <cstddef>
#include <limits>
#include <vector>

namespace kestrel::models {

class ObstacleMap {
 public:
  static constexpr int kMaxNearest = 16;

  // Up to m (<= kMaxNearest) nearest obstacle points to p, nearest first; returns how
  // many were found (0 when the map is empty). Searches the current frame first and the
  // keyframes when p is outside the current field of view (paper IV-2).
  int nearest_obstacles(const Eigen::Vector3d& p, int m, Eigen::Vector3d* points,
                        double* distances_m) const;
  // The nearest Edge KD-tree point to p; false when there are no edge points.
  bool nearest_edge(const Eigen::Vector3d& p, Eigen::Vector3d* edge_point,
                    double* distance_m = nullptr) const;
  // Distance to the nearest obstacle point; +inf when the map is empty.
  double nearest_distance(const Eigen::Vector3d& p) const;
  // True when the frame could not see (most of the centre invalid): the MPC must treat a
  // blind map as unsafe, never as free space.
  bool blind() const;

  std::size_t obstacle_point_count() const;
  std::size_t edge_point_count() const;
  std::size_t keyframe_count() const;

  // Builds a single-frame map from given points (tests, synthetic snapshots); the field
  // of view is unlimited, so every query uses these points.
  void build_from_points(const std::vector<Eigen::Vector3d>& obstacle_points,
                         const std::vector<Eigen::Vector3d>& edge_points, bool blind = false);
};

}  // namespace kestrel::models
