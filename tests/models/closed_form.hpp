#pragma once
// Test helper: the exact solution of the point-mass model with drag off, an independent
// check on both RK4 and CVODE. Per axis, with the input held over [0, t]:
//   a(t) = K u + (a0 - K u) e^{-t/tau}
//   v(t) = v0 + (K u - g_i) t + (a0 - K u) tau (1 - e^{-t/tau})
//   p(t) = p0 + v0 t + (K u - g_i) t^2 / 2 + (a0 - K u) tau (t - tau (1 - e^{-t/tau}))
//   yaw(t) = k yc + (yaw0 - k yc) e^{-t/tau_yaw}
// (g_i = g on z only: `a` includes gravity compensation.)
#include <cmath>
#include <vector>

#include "models/point_mass/point_mass.hpp"

namespace kestrel::models::testing {

inline State closed_form_step(const State& x, const Input& u, double t,
                              const PointMassParams& prm) {
  State out = x;
  for (int i = 0; i < 3; ++i) {
    const double tau = 1.0 / prm.tau_inv_a_per_s(i);
    const double target = prm.gain_a(i) * u(kAcx + i);
    const double g = i == 2 ? prm.gravity_mps2 : 0.0;
    const double a0 = x(kAx + i), v0 = x(kVx + i), p0 = x(kPx + i);
    const double decay = std::exp(-t / tau);
    const double one_minus = -std::expm1(-t / tau);  // 1 - e^{-t/tau}, exact for small t
    out(kAx + i) = target + (a0 - target) * decay;
    out(kVx + i) = v0 + (target - g) * t + (a0 - target) * tau * one_minus;
    out(kPx + i) =
        p0 + v0 * t + 0.5 * (target - g) * t * t + (a0 - target) * tau * (t - tau * one_minus);
  }
  const double target_yaw = prm.gain_yaw * u(kYawCmd);
  out(kYaw) = target_yaw + (x(kYaw) - target_yaw) * std::exp(-t * prm.tau_inv_yaw_per_s);
  return out;
}

inline std::vector<State> closed_form_trajectory(const State& x0, const std::vector<Input>& inputs,
                                                 double dt, const PointMassParams& prm) {
  std::vector<State> out{x0};
  State x = x0;
  for (const Input& u : inputs) {
    x = closed_form_step(x, u, dt, prm);
    out.push_back(x);
  }
  return out;
}

}  // namespace kestrel::models::testing
