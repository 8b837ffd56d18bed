#pragma once
// The plain types that cross channels. Header-only. Frames: world is ENU (z up), body is
// FLU (x forward, y left, z up) as ROS REP-103; quaternions rotate body -> world.
// Large payloads (images, obstacle maps) travel as Handle<> into a producer's Pool.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "executive/base/pool.hpp"
#include "executive/base/time.hpp"
#include "executive/ports.hpp"

namespace kestrel::models {
class ObstacleMap;  // models/obstacle_map/obstacle_map.hpp
}

namespace kestrel::msg {

constexpr double kGravity_mps2 = 9.81;

// The vehicle's state, true (from the plant) or estimated (with noise).
struct VehicleState {
  Nanoseconds t_ns = 0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();             // world
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // body -> world
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();           // world
  // Specific thrust acceleration in world (thrust / mass; hover = (0, 0, g)): the
  // point-mass model's `a`, which includes gravity compensation.
  Eigen::Vector3d thrust_accel_mps2 = Eigen::Vector3d(0, 0, kGravity_mps2);
  Eigen::Vector3d angular_velocity_radps = Eigen::Vector3d::Zero();  // body
  double yaw_rad = 0.0;
};

// What the MPC (or a brake) commands the flight controller: a world-frame specific-thrust
// acceleration INCLUDING gravity compensation (hover = (0, 0, 9.81); the reference bounds
// are |a_xy| <= 10 and a_z in [5, 15] m/s^2) and a yaw angle.
enum class CommandSource : std::uint8_t { kMpc = 0, kBrake = 1, kHold = 2 };
struct AccelerationCommand {
  Nanoseconds t_ns = 0;
  Eigen::Vector3d accel_mps2 = Eigen::Vector3d(0, 0, kGravity_mps2);
  double yaw_rad = 0.0;
  CommandSource source = CommandSource::kHold;
};

// A depth image as captured. Encodings: 16-bit unsigned (value * scale_m metres; TUM
// uses scale 1/5000, millimetres 0.001) or 32-bit float metres. Invalid: 0, NaN, inf,
// 65535 and anything outside the perception's [depth_min, depth_max].
enum class DepthEncoding : std::uint8_t { kU16 = 0, kF32 = 1 };
struct DepthImage {
  int width = 0;
  int height = 0;
  DepthEncoding encoding = DepthEncoding::kF32;
  double scale_m = 1.0;             // metres per unit (kU16 only)
  std::vector<std::uint8_t> bytes;  // row-major; reserved for the maximum size up front
  const float* f32() const { return reinterpret_cast<const float*>(bytes.data()); }
  const std::uint16_t* u16() const { return reinterpret_cast<const std::uint16_t*>(bytes.data()); }
  float* f32() { return reinterpret_cast<float*>(bytes.data()); }
  std::uint16_t* u16() { return reinterpret_cast<std::uint16_t*>(bytes.data()); }
};

// The pinhole intrinsics of a depth image, in its own (full-resolution) pixels. Camera
// frame: x right, y down, z forward (the optical axis); pixel (u, v) — u the column, v the
// row, both from 0 at the top left — looks along ((u - cx) / fx, (v - cy) / fy, 1). The
// zeros below are no camera: whoever makes a frame sets them.
struct CameraIntrinsics {
  int width_px = 0;
  int height_px = 0;
  double fx_px = 0, fy_px = 0;
  double cx_px = 0, cy_px = 0;
};

// Where the camera sits on the body: p_body = rotation_body_from_camera * p_camera +
// translation_body_from_camera_m (the columns of the rotation are the camera axes in FLU).
struct CameraMount {
  Eigen::Matrix3d rotation_body_from_camera = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation_body_from_camera_m = Eigen::Vector3d::Zero();
};

// A depth image with everything needed to place its pixels in the world: the camera that
// took it (intrinsics, mount) and the body pose at capture. The frame's maker (the
// simulated camera, a driver) is the one source of these; readers take them from here.
struct DepthFrame {
  Nanoseconds capture_ns = 0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();             // body in world at capture
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // body -> world at capture
  CameraIntrinsics intrinsics;
  CameraMount mount;
  Handle<DepthImage> image;
};

// An immutable obstacle map (dual KD-trees + keyframes) built by perception.
struct ObstacleSnapshot {
  Nanoseconds capture_ns = 0;
  Handle<models::ObstacleMap> map;
};

// Where to fly: a goal point and the desired speed. `forward_task` means "keep flying
// along the goal direction" (the goal is only a heading).
struct Goal {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  double desired_speed_mps = 0.0;
  bool forward_task = false;
};

// The MPC's predicted trajectory for pictures and logs.
constexpr int kMaxHorizon = 64;
struct PredictedHorizon {
  Nanoseconds t_ns = 0;
  int steps = 0;
  std::array<Eigen::Vector3d, kMaxHorizon + 1> position_m{};
  std::array<Eigen::Vector3d, kMaxHorizon + 1> velocity_mps{};
};

enum class MpcFallback : std::uint8_t {
  kNone = 0,
  kBlind = 1,           // perception says the frame is blind: never treated as free space
  kSolverFailed = 2,    // Ipopt returned an error status
  kStillColliding = 3,  // the solution passes closer than the vehicle radius + d_s
  kBadState = 4,        // NaN / inf in the state estimate
  kNoSnapshot = 5,      // no obstacle snapshot yet
  kNoState = 6,
  kStaleSnapshot = 7,  // the newest snapshot's capture is older than max_snapshot_age_s
  kStaleState = 8,     // the newest state estimate is older than max_state_age_s
  kCount,              // the number of reasons above (array sizes, loops), not a reason
};
inline const char* to_string(MpcFallback f) {
  switch (f) {
    case MpcFallback::kNone: return "none";
    case MpcFallback::kBlind: return "blind";
    case MpcFallback::kSolverFailed: return "solver_failed";
    case MpcFallback::kStillColliding: return "still_colliding";
    case MpcFallback::kBadState: return "bad_state";
    case MpcFallback::kNoSnapshot: return "no_snapshot";
    case MpcFallback::kNoState: return "no_state";
    case MpcFallback::kStaleSnapshot: return "stale_snapshot";
    case MpcFallback::kStaleState: return "stale_state";
    case MpcFallback::kCount: break;
  }
  return "unknown";
}

// The MPC's stuck escape (plugins/mpc/escape.hpp): kNoPassage ends the run ("no_passage").
enum class MpcEscape : std::uint8_t { kNone = 0, kBackOff = 1, kAttempt = 2, kNoPassage = 3 };

struct MpcStatus {
  Nanoseconds t_ns = 0;
  int iterations = 0;                  // Ipopt iterations summed over the rounds
  int rounds = 0;                      // solve / re-query rounds
  Nanoseconds solve_ns = 0;            // wall time of the whole step's solving (informational)
  double predicted_clearance_m = 0.0;  // min distance of the plan to obstacle points
  MpcFallback fallback = MpcFallback::kNone;
  int solver_status = 0;  // Ipopt ApplicationReturnStatus of the last round
  MpcEscape escape = MpcEscape::kNone;
};

// Fault injection `nan` (executive/fault.hpp): `value` (NaN unless the fault gives one, e.g.
// 1e20 for a huge finite number) in every floating-point field.
inline void kestrel_poison(VehicleState& s, double value) {
  s.position_m.setConstant(value);
  s.orientation.coeffs().setConstant(value);
  s.velocity_mps.setConstant(value);
  s.thrust_accel_mps2.setConstant(value);
  s.angular_velocity_radps.setConstant(value);
  s.yaw_rad = value;
}
inline void kestrel_poison(AccelerationCommand& c, double value) {
  c.accel_mps2.setConstant(value);
  c.yaw_rad = value;
}
inline void kestrel_poison(DepthFrame& f, double value) {
  f.position_m.setConstant(value);
  f.orientation.coeffs().setConstant(value);
}
inline void kestrel_poison(Goal& g, double value) {
  g.position_m.setConstant(value);
  g.desired_speed_mps = value;
}

}  // namespace kestrel::msg

KESTREL_MESSAGE(kestrel::msg::VehicleState, "kestrel.VehicleState");
KESTREL_MESSAGE(kestrel::msg::AccelerationCommand, "kestrel.AccelerationCommand");
KESTREL_MESSAGE(kestrel::msg::DepthFrame, "kestrel.DepthFrame");
KESTREL_MESSAGE(kestrel::msg::ObstacleSnapshot, "kestrel.ObstacleSnapshot");
KESTREL_MESSAGE(kestrel::msg::Goal, "kestrel.Goal");
KESTREL_MESSAGE(kestrel::msg::PredictedHorizon, "kestrel.PredictedHorizon");
KESTREL_MESSAGE(kestrel::msg::MpcStatus, "kestrel.MpcStatus");
