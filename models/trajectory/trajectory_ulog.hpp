#pragma once
// A PX4 ULog as a trajectory (docs/logs.md, "verify on a ULog").
//
// Position from `vehicle_local_position` (x, y, z, vx, vy, vz), else `vehicle_odometry`
// (position[3], velocity[3], q[4]), or the topic named in options.topic; the lowest instance
// with samples. Attitude from `vehicle_attitude.q` (body FRD -> NED, w first), slerped to
// each position time (the odometry topic's own q when that is the track). PX4's local frame
// is NED (x north, y east, z down); the trajectory is ENU with a FLU body:
//   x_enu = y_ned, y_enu = x_ned, z_enu = -z_ned;  q_enu_flu = q_enu_ned * q_ned_frd * q_frd_flu.
// Times are the topic's `timestamp` [us since boot] times 1000, exact in int64 ns.
// Notes: the source topics, logging dropouts, damage (where reading stopped), samples left
// out (NaN position, time not increasing). Throws ConfigError when no track can be made.
#include "models/trajectory/trajectory.hpp"
#include "models/ulog/ulog.hpp"

namespace kestrel::models {

Trajectory ulog_trajectory(const UlogFile& log, const TrajectoryReadOptions& options);

}  // namespace kestrel::models
