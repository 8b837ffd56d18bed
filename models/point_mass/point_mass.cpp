#include "models/point_mass/point_mass.hpp"

#include <Eigen/Geometry>  // cross(): without it the template is declared but never defined (link error)
#include <cmath>
#include <unsupported/Eigen/AutoDiff>

#include "executive/base/params.hpp"

extern const char kestrel_point_mass_yaml[];

namespace kestrel::models {
namespace {

template <typename S>
using Vec = Eigen::Matrix<S, kStateDim, 1>;
template <typename S>
using In = Eigen::Matrix<S, kInputDim, 1>;

// The dynamics, generic in the scalar so the same code yields values and exact
// derivatives (S = AutoDiffScalar).
template <typename S>
Vec<S> derivative(const Vec<S>& x, const In<S>& u, const PointMassParams& prm) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  Vec<S> dx;
  for (int i = 0; i < 3; ++i) dx(kPx + i) = x(kVx + i);
  dx(kYaw) = (S(prm.gain_yaw) * u(kYawCmd) - x(kYaw)) * S(prm.tau_inv_yaw_per_s);
  Eigen::Matrix<S, 3, 1> v(x(kVx), x(kVy), x(kVz));
  Eigen::Matrix<S, 3, 1> drag = Eigen::Matrix<S, 3, 1>::Zero();
  if (prm.drag_enabled()) {
    // Body axes from thrust direction and yaw (z_b = a / |a|, x_b in the yaw plane).
    Eigen::Matrix<S, 3, 1> a(x(kAx), x(kAy), x(kAz));
    const S a_norm = sqrt(a.squaredNorm() + S(1e-12));
    Eigen::Matrix<S, 3, 1> zb = a / a_norm;
    Eigen::Matrix<S, 3, 1> xc(cos(x(kYaw)), sin(x(kYaw)), S(0));
    Eigen::Matrix<S, 3, 1> yb = zb.cross(xc);
    yb /= sqrt(yb.squaredNorm() + S(1e-12));
    Eigen::Matrix<S, 3, 1> xb = yb.cross(zb);
    // R D R^T v = sum_i d_i (b_i . v) b_i
    drag = S(prm.drag_per_s.x()) * xb.dot(v) * xb + S(prm.drag_per_s.y()) * yb.dot(v) * yb +
           S(prm.drag_per_s.z()) * zb.dot(v) * zb;
  }
  dx(kVx) = x(kAx) - drag(0);
  dx(kVy) = x(kAy) - drag(1);
  dx(kVz) = x(kAz) - S(prm.gravity_mps2) - drag(2);
  for (int i = 0; i < 3; ++i)
    dx(kAx + i) = (S(prm.gain_a(i)) * u(kAcx + i) - x(kAx + i)) * S(prm.tau_inv_a_per_s(i));
  return dx;
}

template <typename S>
Vec<S> rk4(const Vec<S>& x0, const In<S>& u, double dt, int substeps, const PointMassParams& prm) {
  const int n = substeps < 1 ? 1 : substeps;
  const S h = S(dt / n);
  Vec<S> x = x0;
  for (int i = 0; i < n; ++i) {
    const Vec<S> k1 = derivative<S>(x, u, prm);
    const Vec<S> k2 = derivative<S>(x + (h / S(2)) * k1, u, prm);
    const Vec<S> k3 = derivative<S>(x + (h / S(2)) * k2, u, prm);
    const Vec<S> k4 = derivative<S>(x + h * k3, u, prm);
    x = x + (h / S(6)) * (k1 + S(2) * k2 + S(2) * k3 + k4);
  }
  return x;
}

}  // namespace

const char* point_mass_default_yaml() { return kestrel_point_mass_yaml; }

PointMassParams load_point_mass_params(const std::string& yaml_text, const std::string& source) {
  const Params defaults =
      Params::from_text(kestrel_point_mass_yaml, "models/params/point_mass.yaml");
  const Params p = yaml_text.empty()
                       ? defaults
                       : Params::overlay(defaults, Params::from_text(yaml_text, source));
  PointMassParams out;
  out.tau_inv_a_per_s = p.get_vec3("tau_inv_a_per_s");
  out.gain_a = p.get_vec3("gain_a");
  out.tau_inv_yaw_per_s = p.get_positive("tau_inv_yaw_per_s");
  out.gain_yaw = p.get_double("gain_yaw");
  const bool drag_on = p.get_bool("drag_enabled");
  out.drag_per_s = drag_on ? p.get_vec3("drag_per_s") : Eigen::Vector3d::Zero();
  out.gravity_mps2 = p.get_positive("gravity_mps2");
  for (int i = 0; i < 3; ++i) {
    if (!(out.tau_inv_a_per_s(i) > 0)) p.fail("tau_inv_a_per_s", "every entry must be > 0");
    if (out.drag_per_s(i) < 0) p.fail("drag_per_s", "every entry must be >= 0");
  }
  return out;
}

State point_mass_derivative(const State& x, const Input& u, const PointMassParams& params) {
  return derivative<double>(x, u, params);
}

State rk4_step(const State& x, const Input& u, double dt_s, int substeps,
               const PointMassParams& params) {
  return rk4<double>(x, u, dt_s, substeps, params);
}

State rk4_step_with_jacobians(const State& x, const Input& u, double dt_s, int substeps,
                              const PointMassParams& params, StateJacobian* dx_next_dx,
                              InputJacobian* dx_next_du) {
  constexpr int kN = kStateDim + kInputDim;
  using Deriv = Eigen::Matrix<double, kN, 1>;
  using AD = Eigen::AutoDiffScalar<Deriv>;
  Vec<AD> xa;
  In<AD> ua;
  for (int i = 0; i < kStateDim; ++i) xa(i) = AD(x(i), kN, i);
  for (int j = 0; j < kInputDim; ++j) ua(j) = AD(u(j), kN, kStateDim + j);
  const Vec<AD> next = rk4<AD>(xa, ua, dt_s, substeps, params);
  State value;
  for (int i = 0; i < kStateDim; ++i) {
    value(i) = next(i).value();
    if (dx_next_dx)
      dx_next_dx->row(i) = next(i).derivatives().template head<kStateDim>().transpose();
    if (dx_next_du)
      dx_next_du->row(i) = next(i).derivatives().template tail<kInputDim>().transpose();
  }
  return value;
}

double wrap_angle(double angle_rad) {
  double a = std::fmod(angle_rad + M_PI, 2.0 * M_PI);
  if (a <= 0) a += 2.0 * M_PI;
  return a - M_PI;
}

}  // namespace kestrel::models
