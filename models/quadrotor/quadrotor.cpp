#include "models/quadrotor/quadrotor.hpp"

#include <algorithm>
#include <cmath>

extern const char kestrel_quadrotor_yaml[];

namespace kestrel::models {
namespace {

constexpr int kP = 0, kV = 3, kQ = 6, kT = 10;

Eigen::Quaterniond quaternion_of(const PlantVector& x) {
  Eigen::Quaterniond q(x(kQ), x(kQ + 1), x(kQ + 2), x(kQ + 3));
  q.normalize();
  return q;
}

// Attitude with body z along `z_axis` (unit) and body x in the vertical plane of `yaw`.
Eigen::Quaterniond attitude_from_thrust_and_yaw(const Eigen::Vector3d& z_axis, double yaw) {
  const Eigen::Vector3d x_course(std::cos(yaw), std::sin(yaw), 0.0);
  Eigen::Vector3d y_b = z_axis.cross(x_course);
  const double n = y_b.norm();
  // z_b horizontal along the course (tilt 90 deg) cannot happen under the tilt limit;
  // fall back to the world y axis rotated by yaw all the same.
  y_b = n > 1e-9 ? Eigen::Vector3d(y_b / n) : Eigen::Vector3d(-std::sin(yaw), std::cos(yaw), 0.0);
  const Eigen::Vector3d x_b = y_b.cross(z_axis);
  Eigen::Matrix3d r;
  r.col(0) = x_b;
  r.col(1) = y_b;
  r.col(2) = z_axis;
  return Eigen::Quaterniond(r).normalized();
}

}  // namespace

const char* quadrotor_default_yaml() { return kestrel_quadrotor_yaml; }

QuadrotorParams load_quadrotor_params(const Params& p) {
  QuadrotorParams out;
  out.mass_kg = p.get_positive("mass_kg");
  out.gravity_mps2 = p.get_positive("gravity_mps2");
  out.thrust_to_weight = p.get_in_range("thrust_to_weight", 1.0, 20.0);
  out.min_thrust_to_weight = p.get_in_range("min_thrust_to_weight", 0.0, 1.0);
  out.tau_attitude_s = p.get_positive("tau_attitude_s");
  out.tau_thrust_s = p.get_positive("tau_thrust_s");
  out.tilt_max_rad = p.get_in_range("tilt_max_rad", 0.05, 1.5);
  out.drag_per_s = p.get_vec3("drag_per_s");
  out.latency_s = p.get_in_range("latency_s", 0.0, 1.0);
  out.substep_s = p.get_in_range("substep_s", 1e-5, 0.05);
  out.wind_enabled = p.get_bool("wind_enabled");
  out.wind_mean_mps = p.get_vec3("wind_mean_mps");
  out.gust_sigma_mps = p.get_in_range("gust_sigma_mps", 0.0, 50.0);
  out.gust_tau_s = p.get_positive("gust_tau_s");
  for (int i = 0; i < 3; ++i)
    if (!(out.drag_per_s(i) >= 0)) p.fail("drag_per_s", "every entry must be >= 0");
  if (out.min_thrust_to_weight >= out.thrust_to_weight)
    p.fail("min_thrust_to_weight", "must be < thrust_to_weight");
  return out;
}

QuadrotorParams load_quadrotor_params(const std::string& yaml_text, const std::string& source) {
  const Params defaults = Params::from_text(kestrel_quadrotor_yaml, "models/params/quadrotor.yaml");
  return load_quadrotor_params(
      yaml_text.empty() ? defaults
                        : Params::overlay(defaults, Params::from_text(yaml_text, source)));
}

double QuadrotorState::yaw_rad() const {
  const Eigen::Vector3d x_b = orientation * Eigen::Vector3d::UnitX();
  return std::atan2(x_b.y(), x_b.x());
}

PlantTarget plant_target(const QuadrotorCommand& command, const QuadrotorParams& prm) {
  const Eigen::Vector3d& a = command.accel_mps2;
  const double t_min = prm.min_thrust_to_weight * prm.gravity_mps2;
  const double t_max = prm.thrust_to_weight * prm.gravity_mps2;
  const double horizontal = std::hypot(a.x(), a.y());
  const double tan_max = std::tan(prm.tilt_max_rad);
  Eigen::Vector3d z_axis;
  double thrust;
  if (a.z() > 0 && horizontal <= a.z() * tan_max) {
    thrust = a.norm();
    z_axis = a / thrust;
  } else {
    // Outside the cone: keep the vertical part, shrink the horizontal to the cone edge.
    const Eigen::Vector2d dir = horizontal > 1e-12
                                    ? Eigen::Vector2d(a.x() / horizontal, a.y() / horizontal)
                                    : Eigen::Vector2d(1.0, 0.0);
    const double s = std::sin(prm.tilt_max_rad), c = std::cos(prm.tilt_max_rad);
    z_axis = Eigen::Vector3d(s * dir.x(), s * dir.y(), c);
    thrust = a.z() > 0 ? a.z() / c : t_min;
  }
  PlantTarget target;
  target.thrust_mps2 = std::clamp(thrust, t_min, t_max);
  target.attitude = attitude_from_thrust_and_yaw(z_axis, command.yaw_rad);
  return target;
}

Eigen::Vector3d attitude_rate(const Eigen::Quaterniond& q, const Eigen::Quaterniond& target,
                              double tau_s) {
  Eigen::Quaterniond err = q.conjugate() * target;  // body-frame rotation to the target
  if (err.w() < 0) err.coeffs() = -err.coeffs();    // the shorter way round
  const Eigen::Vector3d v = err.vec();
  const double n = v.norm();
  // Log map: rotation vector = 2 atan2(|v|, w) v / |v|, smooth at |v| -> 0 (limit 2 v / w).
  const double scale = n > 1e-12 ? 2.0 * std::atan2(n, err.w()) / n : 2.0 / err.w();
  return (scale / tau_s) * v;
}

PlantVector plant_derivative(const PlantVector& x, const PlantTarget& target,
                             const Eigen::Vector3d& wind_mps, const QuadrotorParams& prm) {
  const Eigen::Quaterniond q = quaternion_of(x);
  const Eigen::Matrix3d r = q.toRotationMatrix();
  const Eigen::Vector3d v = x.segment<3>(kV);
  const Eigen::Vector3d air_body = r.transpose() * (v - wind_mps);
  const Eigen::Vector3d drag = r * prm.drag_per_s.cwiseProduct(air_body);
  const Eigen::Vector3d omega = attitude_rate(q, target.attitude, prm.tau_attitude_s);
  // q' = 1/2 q (x) (0, omega), on the stored (unnormalised) q so its norm is kept.
  const Eigen::Quaterniond q_raw(x(kQ), x(kQ + 1), x(kQ + 2), x(kQ + 3));
  const Eigen::Quaterniond q_dot = q_raw * Eigen::Quaterniond(0.0, omega.x(), omega.y(), omega.z());
  PlantVector dx;
  dx.segment<3>(kP) = v;
  dx.segment<3>(kV) = x(kT) * r.col(2) - Eigen::Vector3d(0, 0, prm.gravity_mps2) - drag;
  dx(kQ) = 0.5 * q_dot.w();
  dx.segment<3>(kQ + 1) = 0.5 * q_dot.vec();
  dx(kT) = (target.thrust_mps2 - x(kT)) / prm.tau_thrust_s;
  return dx;
}

PlantVector to_vector(const QuadrotorState& s) {
  PlantVector x;
  x.segment<3>(kP) = s.position_m;
  x.segment<3>(kV) = s.velocity_mps;
  x(kQ) = s.orientation.w();
  x.segment<3>(kQ + 1) = s.orientation.vec();
  x(kT) = s.thrust_mps2;
  return x;
}

QuadrotorState from_vector(const PlantVector& x, const PlantTarget& target,
                           const QuadrotorParams& prm) {
  QuadrotorState s;
  s.position_m = x.segment<3>(kP);
  s.velocity_mps = x.segment<3>(kV);
  s.orientation = quaternion_of(x);
  s.thrust_mps2 = x(kT);
  s.angular_velocity_radps = attitude_rate(s.orientation, target.attitude, prm.tau_attitude_s);
  return s;
}

// ---- QuadrotorPlant -------------------------------------------------------------------

QuadrotorPlant::QuadrotorPlant(const QuadrotorParams& params, std::uint64_t seed)
    : params_(params), rng_(seed) {
  latency_ns_ = from_seconds(params_.latency_s);
  substep_ns_ = std::max<Nanoseconds>(1, from_seconds(params_.substep_s));
  // Pending commands are at least one sub-step apart and at most latency ahead.
  ring_.resize(static_cast<std::size_t>(latency_ns_ / substep_ns_ + 3));
  reset(0, Eigen::Vector3d::Zero(), 0.0);
}

void QuadrotorPlant::reset(Nanoseconds t_ns, const Eigen::Vector3d& position_m, double yaw_rad) {
  t_ns_ = t_ns;
  head_ = count_ = 0;
  applied_.accel_mps2 = Eigen::Vector3d(0, 0, params_.gravity_mps2);
  applied_.yaw_rad = yaw_rad;
  target_ = plant_target(applied_, params_);
  QuadrotorState s;
  s.position_m = position_m;
  s.orientation = target_.attitude;
  s.thrust_mps2 = target_.thrust_mps2;
  x_ = to_vector(s);
  gust_.setZero();
  wind_ = params_.wind_enabled ? params_.wind_mean_mps : Eigen::Vector3d::Zero();
}

void QuadrotorPlant::command(Nanoseconds t_ns, const QuadrotorCommand& command) {
  if (!command.accel_mps2.allFinite() || !std::isfinite(command.yaw_rad)) return;
  const Nanoseconds effective = t_ns + latency_ns_;
  if (count_ > 0) {
    Pending& last = ring_[(head_ + count_ - 1) % ring_.size()];
    if (effective - last.effective_ns < substep_ns_ || count_ == ring_.size()) {
      last.command = command;  // coalesce: keeps the ring bounded whatever the caller does
      return;
    }
  }
  ring_[(head_ + count_) % ring_.size()] = Pending{effective, command};
  ++count_;
}

void QuadrotorPlant::apply_due_commands() {
  bool changed = false;
  while (count_ > 0 && ring_[head_].effective_ns <= t_ns_) {
    applied_ = ring_[head_].command;
    head_ = (head_ + 1) % ring_.size();
    --count_;
    changed = true;
  }
  if (changed) target_ = plant_target(applied_, params_);
}

void QuadrotorPlant::update_wind(double h_s) {
  if (!params_.wind_enabled) return;
  // Exact discretisation of the Ornstein-Uhlenbeck process over h.
  const double decay = std::exp(-h_s / params_.gust_tau_s);
  const double spread = params_.gust_sigma_mps * std::sqrt(1.0 - decay * decay);
  for (int i = 0; i < 3; ++i) gust_(i) = decay * gust_(i) + spread * normal_(rng_);
  wind_ = params_.wind_mean_mps + gust_;
}

void QuadrotorPlant::advance_to(Nanoseconds t_end_ns) {
  while (t_ns_ < t_end_ns) {
    apply_due_commands();
    Nanoseconds next = std::min(t_ns_ + substep_ns_, t_end_ns);
    if (count_ > 0 && ring_[head_].effective_ns < next)
      next = ring_[head_].effective_ns;  // > t_ns_ here
    const double h = to_seconds(next - t_ns_);
    update_wind(h);
    const PlantVector k1 = plant_derivative(x_, target_, wind_, params_);
    const PlantVector k2 = plant_derivative(x_ + 0.5 * h * k1, target_, wind_, params_);
    const PlantVector k3 = plant_derivative(x_ + 0.5 * h * k2, target_, wind_, params_);
    const PlantVector k4 = plant_derivative(x_ + h * k3, target_, wind_, params_);
    x_ += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    x_.segment<4>(kQ).normalize();  // RK4 drifts off the unit sphere by O(h^5) per step
    t_ns_ = next;
  }
  apply_due_commands();
}

QuadrotorState QuadrotorPlant::state() const { return from_vector(x_, target_, params_); }

}  // namespace kestrel::models
