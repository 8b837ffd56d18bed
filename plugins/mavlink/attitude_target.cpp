#include "plugins/mavlink/attitude_target.hpp"

#include <algorithm>
#include <cmath>

namespace kestrel::mavlink {

AttitudeThrust attitude_thrust_from_accel(const Eigen::Vector3d& accel_enu_mps2, double yaw_rad,
                                          const AttitudeTargetSettings& s) {
  Eigen::Vector3d a = accel_enu_mps2;
  // Tilt limit: keep a_z, shrink a_xy into the cone.
  const double tan_max = std::tan(s.tilt_max_rad);
  const double a_xy = a.head<2>().norm();
  if (a.z() <= 1e-6) {
    const Eigen::Vector2d dir =
        a_xy > 1e-9 ? Eigen::Vector2d(a.head<2>() / a_xy) : Eigen::Vector2d(0, 0);
    a = Eigen::Vector3d(dir.x() * std::sin(s.tilt_max_rad), dir.y() * std::sin(s.tilt_max_rad),
                        std::cos(s.tilt_max_rad)) *
        1e-3;
  } else if (a_xy > a.z() * tan_max) {
    a.head<2>() *= a.z() * tan_max / a_xy;
  }
  const Eigen::Vector3d z_b = a.normalized();
  const Eigen::Vector3d x_c(std::cos(yaw_rad), std::sin(yaw_rad), 0.0);
  Eigen::Vector3d y_b = z_b.cross(x_c);
  if (y_b.norm() < 1e-9) y_b = z_b.cross(Eigen::Vector3d::UnitY());  // thrust along the yaw
  y_b.normalize();
  const Eigen::Vector3d x_b = y_b.cross(z_b);
  Eigen::Matrix3d r;
  r << x_b, y_b, z_b;

  AttitudeThrust out;
  out.attitude_enu_flu = Eigen::Quaterniond(r).normalized();
  const double max_thrust = s.thrust_to_weight * s.gravity_mps2;
  out.thrust_mps2 = std::clamp(accel_enu_mps2.z() <= 1e-6 ? 0.0 : a.norm(), 0.0, max_thrust);
  out.thrust_normalized = std::clamp(s.hover_thrust * out.thrust_mps2 / s.gravity_mps2, 0.0, 1.0);
  return out;
}

double thrust_mps2_from_normalized(double thrust_normalized, const AttitudeTargetSettings& s) {
  return thrust_normalized * s.gravity_mps2 / s.hover_thrust;
}

}  // namespace kestrel::mavlink
