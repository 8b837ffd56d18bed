#pragma once
// An autopilot inside the link, for runs without a vehicle (`transport: loopback`): PX4's
// offboard behaviour in miniature, stepped on the executive's clock, so a schedule with the
// link runs in --clock sim (`kestrel budget`, CI) through the whole codec. It speaks only
// MAVLink bytes: it sends HEARTBEAT (1 Hz) and ODOMETRY (stream_rate_hz) frames made with
// our Encoder as PX4 would, and flies the setpoint frames the link sends (parsed back with
// our Parser). The vehicle is the stand-in autopilot's of the whole-flight test
// (tests/plugins/mavlink/standin_autopilot.mjs): a = a_ff + Kv (v_sp + Kp (p_sp - p) - v)
// with a first-order acceleration lag, yaw following its setpoint; SET_ATTITUDE_TARGET is
// flown as thrust / hover_thrust * g along the body axis; no setpoint for 0.5 s (PX4's
// COM_OF_LOSS_T): it brakes on its own. Not a substitute for the real link's tests: it
// never loses, reorders or corrupts a byte.
// Fixed-size state; advance() and receive() allocate nothing.
#include <Eigen/Core>
#include <cstdint>

#include "executive/base/time.hpp"
#include "plugins/mavlink/codec.hpp"

namespace kestrel::mavlink {

struct LoopbackSettings {
  Eigen::Vector3d start_enu_m = Eigen::Vector3d(0, 0, 1);
  double start_yaw_enu_rad = 0.0;
  double stream_rate_hz = 100.0;  // ODOMETRY
  double hover_thrust = 0.345;    // attitude mode: normalized thrust that hovers
  double gravity_mps2 = 9.81;
};

class LoopbackAutopilot {
 public:
  explicit LoopbackAutopilot(const LoopbackSettings& s);

  // Flies up to t_ns (2 ms steps) and hands every frame it sends on the way to
  // on_frame(bytes, count, sent_at_ns), in order.
  template <typename OnFrame>
  void advance(Nanoseconds t_ns, OnFrame&& on_frame) {
    while (sim_ns_ + kStepNs <= t_ns) {
      if (sim_ns_ >= next_heartbeat_ns_) {
        on_frame(frame_, heartbeat_frame(), sim_ns_);
        next_heartbeat_ns_ += kNanosecondsPerSecond;
      }
      if (sim_ns_ >= next_stream_ns_) {
        on_frame(frame_, odometry_frame(), sim_ns_);
        next_stream_ns_ += stream_period_ns_;
      }
      step(kStepNs);
      sim_ns_ += kStepNs;
    }
  }
  // Bytes from the link (its setpoint frames), received at t_ns.
  void receive(const std::uint8_t* bytes, std::size_t n, Nanoseconds t_ns);

  const Eigen::Vector3d& position_ned_m() const { return p_; }
  std::uint64_t setpoints_received() const { return setpoints_; }

 private:
  static constexpr Nanoseconds kStepNs = 2'000'000;
  void step(Nanoseconds dt_ns);
  std::size_t heartbeat_frame();
  std::size_t odometry_frame();

  LoopbackSettings settings_;
  Encoder encoder_{1, kMavCompIdAutopilot1};
  Parser parser_;
  std::uint8_t frame_[kMaxFrameBytes] = {};
  Nanoseconds sim_ns_ = 0, next_stream_ns_ = 0, next_heartbeat_ns_ = 0;
  Nanoseconds stream_period_ns_ = 10'000'000;
  // The vehicle, NED.
  Eigen::Vector3d p_ = Eigen::Vector3d::Zero(), v_ = Eigen::Vector3d::Zero(),
                  a_ = Eigen::Vector3d::Zero();
  double yaw_ = 0.0;
  // The newest setpoint of each kind and when it came (-1: never).
  SetPositionTargetLocalNed position_sp_;
  Nanoseconds position_sp_ns_ = -1;
  SetAttitudeTarget attitude_sp_;
  Nanoseconds attitude_sp_ns_ = -1;
  std::uint64_t setpoints_ = 0;
};

}  // namespace kestrel::mavlink
