#include "plugins/mavlink/frames.hpp"

#include <cmath>
#include <numbers>

namespace kestrel::mavlink {
namespace {

// NED <- ENU: swaps x and y and flips z, a half turn about (1, 1, 0) / sqrt(2).
const Eigen::Quaterniond& ned_from_enu_rotation() {
  static const Eigen::Quaterniond q(0.0, std::sqrt(0.5), std::sqrt(0.5), 0.0);
  return q;
}
// FLU <- FRD: flips y and z, a half turn about x.
const Eigen::Quaterniond& flu_from_frd_rotation() {
  static const Eigen::Quaterniond q(0.0, 1.0, 0.0, 0.0);
  return q;
}

}  // namespace

Eigen::Quaterniond ned_frd_from_enu_flu(const Eigen::Quaterniond& q_enu_flu) {
  return (ned_from_enu_rotation() * q_enu_flu * flu_from_frd_rotation()).normalized();
}

Eigen::Quaterniond enu_flu_from_ned_frd(const Eigen::Quaterniond& q_ned_frd) {
  // Both fixed rotations are half turns: each is its own inverse.
  return (ned_from_enu_rotation() * q_ned_frd * flu_from_frd_rotation()).normalized();
}

double wrap_angle(double rad) {
  constexpr double kPi = std::numbers::pi;
  double r = std::fmod(rad + kPi, 2.0 * kPi);
  if (r <= 0) r += 2.0 * kPi;
  return r - kPi;
}

double yaw_ned_from_enu(double yaw_enu_rad) {
  return wrap_angle(std::numbers::pi / 2 - yaw_enu_rad);
}
double yaw_enu_from_ned(double yaw_ned_rad) {
  return wrap_angle(std::numbers::pi / 2 - yaw_ned_rad);
}

Eigen::Vector3d px4_accel_from_thrust_accel(const Eigen::Vector3d& thrust_accel_enu,
                                            double gravity_mps2) {
  return ned_from_enu(thrust_accel_enu - Eigen::Vector3d(0, 0, gravity_mps2));
}
Eigen::Vector3d thrust_accel_from_px4_accel(const Eigen::Vector3d& accel_ned, double gravity_mps2) {
  return enu_from_ned(accel_ned) + Eigen::Vector3d(0, 0, gravity_mps2);
}

double yaw_of(const Eigen::Quaterniond& q_enu_flu) {
  const Eigen::Vector3d x = q_enu_flu * Eigen::Vector3d::UnitX();
  return std::atan2(x.y(), x.x());
}

}  // namespace kestrel::mavlink
