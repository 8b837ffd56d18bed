#pragma once
// The planner's ObstacleSource over the perception's dual KD-tree map (a thin adapter;
// queries are const and allocation-free).
#include "models/obstacle_map/obstacle_map.hpp"
#include "plugins/mpc/mpc_planner.hpp"

namespace kestrel::mpc {

class MapSource final : public ObstacleSource {
 public:
  explicit MapSource(const models::ObstacleMap* map) : map_(map) {}
  int nearest_obstacles(const Eigen::Vector3d& p, int m, Eigen::Vector3d* points,
                        double* distances_m) const override {
    return map_->nearest_obstacles(p, m, points, distances_m);
  }
  bool nearest_edge(const Eigen::Vector3d& p, Eigen::Vector3d* edge_point) const override {
    return map_->nearest_edge(p, edge_point);
  }
  double nearest_distance(const Eigen::Vector3d& p) const override {
    return map_->nearest_distance(p);
  }
  double nearest_distance_within(const Eigen::Vector3d& p, double limit_m) const override {
    return map_->nearest_distance_within(p, limit_m);
  }

 private:
  const models::ObstacleMap* map_;
};

}  // namespace kestrel::mpc
