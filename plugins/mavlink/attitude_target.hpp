#pragma once
// The small geometric controller of the attitude-target output mode (for flight
// controllers without a position controller, like the paper's Betaflight FC): a world
// specific-thrust command (ENU, gravity included: hover = (0, 0, g)) and a yaw become an
// attitude (ENU/FLU, body z along the thrust, body x in the yaw's vertical plane) and a
// normalized collective thrust.
//
//   thrust direction: the command, tilt-limited to tilt_max_rad (a_z kept, a_xy shrunk;
//                     a_z <= 0 gives the cone's edge)
//   thrust magnitude: |a| clamped to [0, thrust_to_weight * g]
//   normalized:       hover_thrust * |a| / g, clamped to [0, 1] (hover_thrust: the stick
//                     fraction that holds the vehicle, PX4's MPC_THR_HOVER)
// Pure arithmetic: no allocation, safe on the real-time path.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace kestrel::mavlink {

struct AttitudeTargetSettings {
  double hover_thrust = 0.345;  // normalized thrust that hovers (1 / thrust_to_weight)
  double thrust_to_weight = 2.9;
  double tilt_max_rad = 1.047;
  double gravity_mps2 = 9.81;
};

struct AttitudeThrust {
  Eigen::Quaterniond attitude_enu_flu = Eigen::Quaterniond::Identity();
  double thrust_mps2 = 0.0;      // specific thrust asked for along body z
  double thrust_normalized = 0;  // 0..1
};

AttitudeThrust attitude_thrust_from_accel(const Eigen::Vector3d& accel_enu_mps2, double yaw_rad,
                                          const AttitudeTargetSettings& s);

// The specific thrust a normalized thrust stands for (the inverse of the map above).
double thrust_mps2_from_normalized(double thrust_normalized, const AttitudeTargetSettings& s);

}  // namespace kestrel::mavlink
