#pragma once
// Writes a trajectory in the formats our reader (trajectory.hpp) and other tools (evo, the
// TUM and EuRoC benchmark scripts) read, so runs and logs can be compared outside Kestrel.
//   tum     "# timestamp tx ty tz qx qy qz qw" then one row per sample, space-separated,
//           seconds, quaternion w last (TUM RGB-D benchmark rules)
//   euroc   "#timestamp [ns],p_RS_R_x [m],...,q_RS_w [],..." then integer nanoseconds,
//           quaternion w first; velocity columns v_RS_R_* when every sample has a velocity
//   kestrel "t_s,px,py,pz,qw,qx,qy,qz[,vx,vy,vz]" (our run folder's trajectory.csv columns)
// Times are written exactly (seconds as integer.nanoseconds), values with 17 significant
// digits: reading the file back gives the same samples. A trajectory without orientation
// is written with the identity quaternion. Not for the real-time path.
#include <string>

#include "models/trajectory/trajectory.hpp"

namespace kestrel::models {

// kTum, kEuroc or kKestrel; throws ConfigError for any other format.
std::string format_trajectory(const Trajectory& trajectory, TrajectoryFormat format);

}  // namespace kestrel::models
