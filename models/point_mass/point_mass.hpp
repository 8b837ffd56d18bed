#pragma once
// The point-mass model the MPC plans with (paper section V-D):
//   p'   = v
//   yaw' = (k_yaw * yaw_cmd - yaw) * tau_inv_yaw
//   v'   = a - g e_z - R D R^T v            (drag off by default: D = 0)
//   a'   = (K_a .* a_cmd - a) .* tau_inv_a   (per axis)
// State x = [p(3), yaw, v(3), a(3)] (world ENU; m, rad, m/s, m/s^2), input
// u = [a_cmd(3), yaw_cmd]. `a` is the specific thrust acceleration in world: it INCLUDES
// gravity compensation (hover: a = (0, 0, g)), matching commanded a_z in [5, 15] m/s^2.
// R is the body -> world attitude implied by thrust direction a and yaw (the paper's R^T
// acts world -> body, so its R^T D R is our R D R^T).
//
// Jacobians are exact, by forward-mode automatic differentiation (Eigen's
// AutoDiffScalar) through the same templated RK4 code: no finite differences, no
// hand-derived drag terms to get wrong. All types are fixed-size: no allocation.
#include <Eigen/Core>
#include <string>

namespace kestrel::models {

struct PointMassParams {
  Eigen::Vector3d tau_inv_a_per_s{6.10, 6.22, 15.80};  // inverse time constants of a
  Eigen::Vector3d gain_a{1.0, 1.0, 1.0};               // K_a (diagonal)
  double tau_inv_yaw_per_s = 6.0;                      // inverse time constant of yaw
  double gain_yaw = 1.0;                               // k_yaw
  Eigen::Vector3d drag_per_s{0.0, 0.0, 0.0};           // D = diag(dx, dy, dz), body frame
  double gravity_mps2 = 9.81;
  bool drag_enabled() const { return drag_per_s.squaredNorm() > 0.0; }
};

// Reads models/params/point_mass.yaml (compiled-in defaults) overlaid by `yaml_text`
// (may be empty). Throws ConfigError naming the key on a bad value.
PointMassParams load_point_mass_params(const std::string& yaml_text = "",
                                       const std::string& source = "<point_mass>");
// The shipped defaults file as text (models/params/point_mass.yaml).
const char* point_mass_default_yaml();

constexpr int kStateDim = 10;
constexpr int kInputDim = 4;
using State = Eigen::Matrix<double, kStateDim, 1>;
using Input = Eigen::Matrix<double, kInputDim, 1>;
using StateJacobian = Eigen::Matrix<double, kStateDim, kStateDim>;
using InputJacobian = Eigen::Matrix<double, kStateDim, kInputDim>;

// Index names into State / Input.
enum StateIndex : int { kPx = 0, kPy, kPz, kYaw, kVx, kVy, kVz, kAx, kAy, kAz };
enum InputIndex : int { kAcx = 0, kAcy, kAcz, kYawCmd };

// Continuous dynamics f(x, u).
State point_mass_derivative(const State& x, const Input& u, const PointMassParams& params);

// Classic RK4 over dt with `substeps` equal sub-steps, input held constant.
State rk4_step(const State& x, const Input& u, double dt_s, int substeps,
               const PointMassParams& params);

// x+ = rk4_step(x, u, ...) with exact d x+/d x and d x+/d u.
State rk4_step_with_jacobians(const State& x, const Input& u, double dt_s, int substeps,
                              const PointMassParams& params, StateJacobian* dx_next_dx,
                              InputJacobian* dx_next_du);

// Wraps an angle to (-pi, pi].
double wrap_angle(double angle_rad);

}  // namespace kestrel::models
