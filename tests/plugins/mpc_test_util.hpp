#pragma once
// Shared helpers of the MPC tests: settings from the shipped defaults, synthetic scenes.
#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "plugins/mpc/mpc_settings.hpp"

namespace kestrel::mpc::test {

// The shipped defaults, with the drag feed-forward off: these tests fly the planner's own
// drag-free model, on which the compensation would be an error (the drag tests set it).
inline MpcSettings default_settings() {
  MpcSettings s = load_mpc_settings(mpc_default_params());
  s.drag_compensation_per_s.setZero();
  return s;
}

// Points on a vertical cylinder (axis through (cx, cy)): `heights` x `angles` samples.
inline std::vector<Eigen::Vector3d> cylinder_points(double cx, double cy, double radius, double z0,
                                                    double z1, int heights, int angles) {
  std::vector<Eigen::Vector3d> pts;
  for (int h = 0; h < heights; ++h)
    for (int a = 0; a < angles; ++a) {
      const double z = heights > 1 ? z0 + (z1 - z0) * h / (heights - 1) : z0;
      const double t = 2 * M_PI * a / angles;
      pts.emplace_back(cx + radius * std::cos(t), cy + radius * std::sin(t), z);
    }
  return pts;
}

}  // namespace kestrel::mpc::test
