#pragma once
// Bringing a logged trajectory into the scene's frame and time window (`kestrel verify
// --frame --transform --t-start --t-end`, docs/logs.md).
//   frame      the frame the file's positions are in: ENU (x east, y north, z up; body FLU)
//              or NED (x north, y east, z down; body FRD), converted to ENU:
//              x_enu = y_ned, y_enu = x_ned, z_enu = -z_ned. A PX4 ULog is always NED and
//              already converted by its reader.
//   transform  from the (ENU) log frame to the scene: p_scene = R p + t, q_scene = R q,
//              v_scene = R v; given as "x,y,z,yaw_deg" (yaw about +z) or "x,y,z,qw,qx,qy,qz".
//   window     keep the samples with t_start_s <= t - t_first <= t_end_s (seconds since the
//              file's first sample, as verify prints times).
#include <optional>
#include <string>

#include "models/trajectory/trajectory.hpp"

namespace kestrel::models {

enum class TrajectoryFrame { kEnu, kNed };

struct TrajectoryAlignment {
  TrajectoryFrame frame = TrajectoryFrame::kEnu;
  Eigen::Vector3d translation_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  std::optional<double> t_start_s;
  std::optional<double> t_end_s;
};

// "enu" | "ned"; throws ConfigError otherwise.
TrajectoryFrame trajectory_frame_from_name(const std::string& name);
// "x,y,z,yaw_deg" or "x,y,z,qw,qx,qy,qz" (quaternion normalised); throws ConfigError.
void parse_transform(const std::string& text, TrajectoryAlignment& alignment);

// Applies frame, transform and window (in that order) and adds a note for each. Throws
// ConfigError when the window is empty or inverted, or NED is asked of a ULog.
void align_trajectory(Trajectory& trajectory, const TrajectoryAlignment& alignment);

}  // namespace kestrel::models
