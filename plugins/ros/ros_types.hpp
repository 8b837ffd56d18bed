#pragma once
// What crosses between the ROS thread and the `ros` task (plugins/ros/ros_link.hpp), and the
// pure conversions between ROS messages and Kestrel's (no master, no node: unit-tested in
// tests/plugins/ros_conversions_test.cpp).
//
// Frames (REP-103 / REP-105): the world is ENU (MAVROS `map`), the body FLU (`base_link`).
// nav_msgs/Odometry carries its twist in child_frame_id (the body); MAVROS's
// PositionTarget on setpoint_raw/local is written in ENU and MAVROS turns it into NED.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "executive/base/time.hpp"
#include "plugins/messages/messages.hpp"

namespace kestrel::ros {

// LEAD NOTE (issue 19 / settings branch): the depth frame's intrinsics belong in
// msg::DepthFrame once that branch adds them. Until then the ROS side carries them here and
// checks each frame's CameraInfo against the intrinsics perception is configured with
// (ros.yaml `expected_*`): a mismatch drops the frame (counted), never a silently wrong model.
struct CameraIntrinsics {
  int width_px = 0;
  int height_px = 0;
  double fx_px = 0.0, fy_px = 0.0, cx_px = 0.0, cy_px = 0.0;
  bool finite() const;
  // Same size and every focal length / centre within tolerance_px.
  bool matches(const CameraIntrinsics& other, double tolerance_px) const;
};

// One odometry message, converted: world ENU, velocity in world, body -> world attitude.
struct OdometrySample {
  std::int64_t received_mono_ns = 0;  // CLOCK_MONOTONIC when the ROS thread took it
  std::int64_t stamp_ns = 0;          // header.stamp
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_velocity_radps = Eigen::Vector3d::Zero();  // body
  bool finite() const;
};

// Yaw (rad, ENU, about z from east) of the body x axis.
double yaw_of(const Eigen::Quaterniond& body_to_world);

// The setpoint the task hands the ROS thread (PositionTarget fields, ENU).
enum class SetpointKind : std::uint8_t { kTrack = 0, kBrake = 1 };
struct Setpoint {
  SetpointKind kind = SetpointKind::kBrake;
  std::uint16_t type_mask = 0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration_mps2 = Eigen::Vector3d::Zero();  // kinematic: gravity removed
  double yaw_rad = 0.0;
};

// mavros_msgs/PositionTarget bits (plugins/ros/msg/PositionTarget.msg).
inline constexpr std::uint8_t kFrameLocalNed = 1;
inline constexpr std::uint16_t kIgnorePosition = 1 | 2 | 4;
inline constexpr std::uint16_t kIgnoreVelocity = 8 | 16 | 32;
inline constexpr std::uint16_t kIgnoreAcceleration = 64 | 128 | 256;
inline constexpr std::uint16_t kIgnoreYaw = 1024;
inline constexpr std::uint16_t kIgnoreYawRate = 2048;
// Position + velocity + acceleration + yaw: only the yaw rate is ignored (2048).
inline constexpr std::uint16_t kTrackTypeMask = kIgnoreYawRate;
// Brake: velocity zero and the yaw held; position and acceleration ignored (2503).
inline constexpr std::uint16_t kBrakeTypeMask =
    kIgnorePosition | kIgnoreAcceleration | kIgnoreYawRate;

// The MPC's command and horizon as a tracking setpoint: position and velocity of the plan one
// MPC step ahead (horizon index 1, or 0 when the plan has no steps), the acceleration
// without gravity (PX4 takes a kinematic acceleration feed-forward), the commanded yaw.
Setpoint track_setpoint(const msg::AccelerationCommand& command,
                        const msg::PredictedHorizon& horizon);
// Velocity zero, the given yaw held.
Setpoint brake_setpoint(double yaw_rad);

// Why the task sent a brake instead of the plan.
enum class BrakeReason : std::uint8_t {
  kNone = 0,
  kNoOdometry,     // none received yet
  kStaleOdometry,  // older than odometry_timeout_ms (a silent MAVROS / estimator)
  kNoDepth,        // no depth frame yet
  kStaleDepth,     // none within depth_timeout_ms (a silent camera driver)
  kSilentPlanner,  // no MPC command within command_timeout_ms
  kPlannerBrake,   // the MPC itself brakes or holds
  kBadCommand,     // NaN / inf in the command or its horizon
  kCount
};
const char* to_string(BrakeReason reason);

// The whole decision, kept pure so it is tested without ROS: a tracking setpoint only when
// odometry, depth and command are all present, fresh and finite; otherwise a brake with its
// reason. Ages are in the executive's time (ns); a negative age means "never received".
struct SetpointInputs {
  std::int64_t odometry_age_ns = -1;
  std::int64_t depth_age_ns = -1;
  std::int64_t command_age_ns = -1;
  const msg::AccelerationCommand* command = nullptr;
  const msg::PredictedHorizon* horizon = nullptr;  // the horizon of that command (same t_ns)
  double hold_yaw_rad = 0.0;                       // the vehicle's yaw, for a brake
};
struct SafetyLimits {
  std::int64_t odometry_timeout_ns = 100'000'000;
  std::int64_t depth_timeout_ns = 200'000'000;
  std::int64_t command_timeout_ns = 100'000'000;
};
Setpoint decide_setpoint(const SetpointInputs& in, const SafetyLimits& limits, BrakeReason* reason);

// Depth encodings of sensor_msgs/Image we take. Returns false for any other (the frame is
// dropped and counted). 16UC1 / mono16: millimetres (REP-118); 32FC1: metres.
bool depth_encoding_of(const std::string& ros_encoding, msg::DepthEncoding* encoding,
                       double* scale_m);

// The visualisation the task hands the ROS thread (fixed size: no allocation per step).
inline constexpr int kMaxMarkerPoints = 4000;
struct Visualisation {
  std::int64_t t_ns = 0;
  Eigen::Vector3d vehicle_m = Eigen::Vector3d::Zero();
  int obstacle_points = 0;
  int edge_points = 0;
  std::array<Eigen::Vector3f, kMaxMarkerPoints> points{};  // obstacles first, then edges
};

}  // namespace kestrel::ros
