#pragma once
// The one place where PX4's frames meet Kestrel's (tested in frames_test.cpp).
//
//   PX4 / MAVLink: local frame NED (x north, y east, z down), body FRD (x forward,
//                  y right, z down); quaternions w x y z rotate body -> local; yaw is the
//                  heading from north, clockwise seen from above.
//   Kestrel:       world ENU (x east, y north, z up), body FLU (x forward, y left, z up),
//                  ROS REP-103; quaternions rotate body -> world; yaw from east,
//                  counter-clockwise seen from above.
//
// Vectors (position, velocity, acceleration): ENU (x, y, z) <-> NED (y, x, -z); the map is
// its own inverse. Body vectors (angular velocity): FLU (x, y, z) <-> FRD (x, -y, -z).
// Orientation: q_ned_frd = Q_NED<-ENU * q_enu_flu * Q_FLU<-FRD, and back with the inverses
// (each fixed rotation is a half turn, its own inverse). Yaw: yaw_ned = pi/2 - yaw_enu.
// Specific thrust: Kestrel's commands carry gravity (hover = (0, 0, g) in ENU); PX4's
// acceleration setpoints do not (hover = 0): a_ned = ned(a_enu - g e_z).
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace kestrel::mavlink {

inline Eigen::Vector3d ned_from_enu(const Eigen::Vector3d& v) { return {v.y(), v.x(), -v.z()}; }
inline Eigen::Vector3d enu_from_ned(const Eigen::Vector3d& v) { return {v.y(), v.x(), -v.z()}; }
inline Eigen::Vector3d frd_from_flu(const Eigen::Vector3d& v) { return {v.x(), -v.y(), -v.z()}; }
inline Eigen::Vector3d flu_from_frd(const Eigen::Vector3d& v) { return {v.x(), -v.y(), -v.z()}; }

// Body -> world orientation, between the two conventions.
Eigen::Quaterniond ned_frd_from_enu_flu(const Eigen::Quaterniond& q_enu_flu);
Eigen::Quaterniond enu_flu_from_ned_frd(const Eigen::Quaterniond& q_ned_frd);

// Heading, wrapped to (-pi, pi].
double yaw_ned_from_enu(double yaw_enu_rad);
double yaw_enu_from_ned(double yaw_ned_rad);
double wrap_angle(double rad);

// Kestrel's specific thrust (gravity included, ENU) -> PX4's acceleration setpoint (NED,
// gravity excluded), and back.
Eigen::Vector3d px4_accel_from_thrust_accel(const Eigen::Vector3d& thrust_accel_enu,
                                            double gravity_mps2);
Eigen::Vector3d thrust_accel_from_px4_accel(const Eigen::Vector3d& accel_ned, double gravity_mps2);

// Yaw (about world z, ENU convention) of the body x axis of an ENU/FLU orientation.
double yaw_of(const Eigen::Quaterniond& q_enu_flu);

}  // namespace kestrel::mavlink
