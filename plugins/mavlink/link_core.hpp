#pragma once
// The link's logic without sockets or threads, so each part is tested alone:
//   Inbound      frames from the autopilot -> the newest vehicle state (ENU/FLU), the
//                autopilot's HEARTBEAT, reboot detection, NaN/inf rejection, counters.
//                Runs on the link's I/O thread.
//   check_safety what must stop the setpoint stream from following the plan: the reason
//                to brake, or kNone. Runs in step().
//   make_*       the setpoint messages (position mode, attitude mode, brake).
// All of it is arithmetic on fixed-size data: no allocation, locking or I/O.
#include <cstdint>

#include "executive/base/time.hpp"
#include "plugins/mavlink/attitude_target.hpp"
#include "plugins/mavlink/codec.hpp"
#include "plugins/messages/messages.hpp"

namespace kestrel::mavlink {

// What the I/O thread knows of the autopilot; handed to step() whole through a Mailbox.
struct LinkSnapshot {
  bool have_state = false;
  msg::VehicleState state;      // world ENU, body FLU; t_ns not set (see state_rx_ns)
  Nanoseconds state_rx_ns = 0;  // monotonic receive time of `state`
  // The autopilot's own timestamp of `state` (ODOMETRY time_usec, or LOCAL_POSITION_NED
  // time_boot_ms), in microseconds since its boot: the setpoints made from this state carry
  // it back (their time_boot_ms), so the autopilot side can measure state -> setpoint.
  std::uint64_t state_time_us = 0;
  std::uint64_t state_count = 0;  // states assembled so far (a new one: count changed)
  bool have_heartbeat = false;
  Nanoseconds heartbeat_rx_ns = 0;  // monotonic receive time of the newest autopilot HEARTBEAT
  Heartbeat heartbeat;
  std::uint8_t autopilot_sysid = 0;
  std::uint8_t autopilot_compid = 0;
  std::uint64_t reboots = 0;
  Nanoseconds reboot_rx_ns = 0;  // when the newest reboot was detected
  std::uint64_t nonfinite_dropped = 0;
  Nanoseconds nonfinite_rx_ns = 0;      // when the newest message with NaN/inf was dropped
  bool nonfinite_pending = false;       // a message was dropped and no good state came since
  std::uint64_t unsupported_frame = 0;  // ODOMETRY in a frame we do not convert (dropped)
  std::uint64_t sequence_gaps = 0;      // frames the autopilot sent that we never saw
  ParserCounters parser;
};

struct InboundSettings {
  Nanoseconds link_timeout_ns = 500'000'000;
  Nanoseconds boot_time_backstep_ns = 100'000'000;
  Nanoseconds odometry_preferred_ns =
      1'000'000'000;  // LPN + AQ used only when no ODOMETRY this long
  double gravity_mps2 = 9.81;
  std::uint8_t target_system = 0;  // 0: the first HEARTBEAT's system id
};

class Inbound {
 public:
  explicit Inbound(const InboundSettings& s) : settings_(s) {}
  // One good frame, received at monotonic time now_ns. Returns true for a HEARTBEAT of
  // the autopilot (the UDP transport learns its address from it).
  bool on_frame(const Frame& f, Nanoseconds now_ns);
  LinkSnapshot& snapshot() { return snapshot_; }
  const LinkSnapshot& snapshot() const { return snapshot_; }

 private:
  bool from_autopilot(const Frame& f) const;
  void check_reboot(const Frame& f, Nanoseconds now_ns);
  void boot_time(std::uint64_t boot_us, bool epoch_source, Nanoseconds now_ns);
  void publish_state(const Eigen::Vector3d& p_ned, const Eigen::Vector3d& v_ned,
                     const Eigen::Quaterniond& q_ned_frd, const Eigen::Vector3d& omega_frd,
                     std::uint64_t time_us, Nanoseconds now_ns);
  void nonfinite(Nanoseconds now_ns);

  InboundSettings settings_;
  LinkSnapshot snapshot_;
  bool have_seq_ = false;
  std::uint8_t last_seq_ = 0;
  Nanoseconds last_rx_ns_ = 0;
  std::uint64_t last_boot_us_[2] = {0, 0};  // [0] time_boot_ms sources, [1] ODOMETRY time_usec
  bool have_boot_[2] = {false, false};
  Nanoseconds odometry_rx_ns_ = 0;
  bool have_odometry_ = false;
  bool have_attitude_ = false;
  AttitudeQuaternion attitude_;
};

// Why the setpoint stream brakes instead of following the plan (highest priority first).
enum class BrakeReason : std::uint8_t {
  kNone = 0,
  kNoLink,        // no HEARTBEAT from the autopilot yet
  kLinkLost,      // HEARTBEAT silent longer than link_timeout_ms
  kReboot,        // the autopilot rebooted less than reboot_hold_ms ago
  kNonFinite,     // the newest message had NaN/inf (dropped), no good state since
  kNoState,       // no vehicle state yet
  kStaleState,    // the newest state is older than state_timeout_ms
  kNoDepth,       // depth connected and no frame within depth_timeout_ms
  kNoCommand,     // no command from the MPC yet
  kStaleCommand,  // the MPC's command is older than command_timeout_ms
  kPlannerBrake,  // the MPC itself braked (passed through as a brake setpoint)
};
constexpr int kBrakeReasons = 11;
const char* to_string(BrakeReason r);

struct SafetySettings {
  Nanoseconds state_timeout_ns = 100'000'000;
  Nanoseconds link_timeout_ns = 500'000'000;
  Nanoseconds command_timeout_ns = 100'000'000;
  Nanoseconds depth_timeout_ns = 200'000'000;
  Nanoseconds reboot_hold_ns = 1'000'000'000;
};

struct SafetyInputs {
  const LinkSnapshot* link = nullptr;
  Nanoseconds now_mono_ns = 0;  // the clock the snapshot's *_rx_ns use
  Nanoseconds release_ns = 0;   // the executive's time (commands and depth frames use it)
  const msg::AccelerationCommand* command = nullptr;
  bool depth_connected = false;
  const msg::DepthFrame* depth = nullptr;
};

BrakeReason check_safety(const SafetyInputs& in, const SafetySettings& s);

// ---- setpoints ---------------------------------------------------------------------------
// Position mode, following the plan: the command's acceleration (gravity removed) and yaw,
// and when `plan` is given the plan's position and velocity (ENU in, NED out).
SetPositionTargetLocalNed position_setpoint(const msg::AccelerationCommand& command,
                                            const Eigen::Vector3d* plan_position_m,
                                            const Eigen::Vector3d* plan_velocity_mps,
                                            double gravity_mps2);
// Position mode, braking: velocity zero (the autopilot brakes within its own limits), yaw
// held at `yaw_enu_rad`; position and acceleration ignored.
SetPositionTargetLocalNed brake_position_setpoint(double yaw_enu_rad);
// Attitude mode: attitude (FRD -> NED) and normalized thrust from a specific-thrust command.
SetAttitudeTarget attitude_setpoint(const Eigen::Vector3d& accel_enu_mps2, double yaw_enu_rad,
                                    const AttitudeTargetSettings& s);
// Attitude mode brake acceleration a = -kp v + g e_z, |a_xy| <= 10, a_z in [5, 15] (the
// MPC's bounds, m/s^2).
Eigen::Vector3d brake_accel(const Eigen::Vector3d& velocity_enu_mps, double kp_per_s,
                            double gravity_mps2);

}  // namespace kestrel::mavlink
