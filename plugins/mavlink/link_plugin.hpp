#pragma once
// The `mavlink` plugin: Kestrel as a MAVLink 2 onboard controller of a PX4 autopilot (or
// any that speaks the same messages). Registered as "mavlink". Other plugins never include
// this header; it is here for the tests and as the plugin's documentation (docs/vehicle.md).
//
// Ports:
//   input  `command`  AccelerationCommand, latest: the MPC's command (or its brake)
//   input  `horizon`  PredictedHorizon, latest, optional: the plan (position mode sends its
//                     position and velocity horizon_lookahead_steps ahead)
//   input  `depth`    DepthFrame, latest, optional: only watched (no frame within
//                     depth_timeout_ms brakes)
//   output `state`    VehicleState: each new vehicle state from the autopilot (ODOMETRY, or
//                     LOCAL_POSITION_NED + ATTITUDE_QUATERNION), in ENU/FLU, t_ns on the
//                     executive's clock (the step's release minus the state's age). Its
//                     thrust_accel_mps2 is the last command sent (MAVLink has no thrust).
// Parameters: plugins/mavlink/mavlink.yaml (compiled in); shared gravity not used.
//
// Threads. configure() opens the transport (UDP or serial) and starts the link's I/O
// thread (not real-time): it polls the descriptor, parses frames (Inbound), hands the
// newest LinkSnapshot to step() through a Mailbox, sends our HEARTBEAT at
// heartbeat_rate_hz and the setpoints step() queues in an SpscRing. step() never blocks:
// it takes the snapshot, checks safety (check_safety: link, reboot, NaN/inf, state age,
// depth age, plan age), and queues either the plan's setpoint (once per new MPC command:
// the MPC's rate) or a brake setpoint (every step) with the reason counted and warned.
// Never arms, never changes the mode, unless request_offboard asks for OFFBOARD once the
// stream has run request_offboard_after_s. Each setpoint's time_boot_ms is the autopilot's
// time of the state it was made from (the plan's starting state; for a brake the newest).
// The I/O thread runs at SCHED_FIFO io_fifo_priority where the process may. It reads at most
// io_max_reads_per_wake datagrams (serial reads) per wake; when more are waiting it counts a
// read-budget hit and sleeps io_poll_ms, so a flood on the port cannot hold a core at that
// priority (the budget is far above what an autopilot sends).
// transport loopback: no socket and no I/O thread; step() exchanges MAVLink bytes with a
// LoopbackAutopilot (loopback.hpp) on the executive's clock (sim runs, kestrel budget).
// report() adds every counter to summary.json and a console line with the safety counts.
//
// step(): no allocation, locking or I/O (it reads CLOCK_MONOTONIC to age the snapshot).
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "executive/mailbox.hpp"
#include "executive/plugin.hpp"
#include "executive/spsc_ring.hpp"
#include "plugins/mavlink/attitude_target.hpp"
#include "plugins/mavlink/codec.hpp"
#include "plugins/mavlink/link_core.hpp"
#include "plugins/mavlink/loopback.hpp"
#include "plugins/mavlink/transport.hpp"
#include "plugins/messages/messages.hpp"

namespace kestrel::mavlink {

// The monotonic clock the link ages its data with; tests replace it.
using MonotonicClock = Nanoseconds (*)();
Nanoseconds monotonic_now();

enum class OutputMode { kPosition, kAttitude };

class MavlinkLinkPlugin final : public Plugin {
 public:
  MavlinkLinkPlugin() = default;
  ~MavlinkLinkPlugin() override;
  void configure(PluginContext& ctx) override;
  void step(const StepContext& ctx) override;
  void stop() override;
  void report(Report& report) const override;

  // For tests: set before configure().
  void set_clock(MonotonicClock clock) { clock_ = clock; }
  // The UDP port bound (udp_port 0 binds an ephemeral one); -1 for serial.
  int bound_port() const;
  std::int64_t braked_steps(BrakeReason r) const { return braked_[static_cast<int>(r)]; }
  std::int64_t brake_events(BrakeReason r) const { return brake_events_[static_cast<int>(r)]; }
  BrakeReason last_reason() const { return last_reason_; }
  std::int64_t setpoints_queued() const { return setpoints_queued_; }
  // I/O thread counters (atomic snapshots).
  std::uint64_t frames_sent() const { return frames_sent_.load(); }
  std::uint64_t datagrams_received() const { return reads_.load(); }
  std::uint64_t read_budget_hits() const { return read_budget_hits_.load(); }
  const LinkSnapshot* snapshot() const { return snapshot_box_.front(); }
  // transport loopback: the autopilot inside the link (nullptr otherwise).
  const LoopbackAutopilot* loopback() const { return loopback_.get(); }

 private:
  struct Outbound {
    bool attitude = false;
    SetPositionTargetLocalNed position;
    SetAttitudeTarget attitude_target;
    Nanoseconds state_rx_ns = 0;  // receive time of the state the plan started from (0: n/a)
    // The autopilot's time (ms since its boot) of the state this setpoint was made from:
    // the plan's starting state, or for a brake the newest state. Sent as time_boot_ms.
    std::uint32_t state_time_ms = 0;
  };
  void io_loop();
  void io_send_outbound(Nanoseconds now);
  void io_send_heartbeat();
  void io_request_offboard(Nanoseconds now);
  template <typename T>
  bool io_send(const T& message);
  void queue(const Outbound& out);
  // Fills the autopilot's ids and the time stamp, encodes; returns the frame length.
  std::size_t encode_outbound(Outbound& out, std::uint8_t target_system, std::uint8_t* buf);
  void record_sent(const Outbound& out, Nanoseconds now);
  // transport loopback: the autopilot inside the link, on the executive's clock.
  void loopback_receive(Nanoseconds now);
  void loopback_send(Outbound out);
  struct Published;
  const Published* plan_state(Nanoseconds command_t_ns) const;

  // Ports.
  InputPort<msg::AccelerationCommand>* command_in_ = nullptr;
  InputPort<msg::PredictedHorizon>* horizon_in_ = nullptr;
  InputPort<msg::DepthFrame>* depth_in_ = nullptr;
  OutputPort<msg::VehicleState>* state_out_ = nullptr;

  // Settings.
  OutputMode mode_ = OutputMode::kPosition;
  SafetySettings safety_;
  InboundSettings inbound_settings_;
  AttitudeTargetSettings attitude_settings_;
  double brake_kp_per_s_ = 2.5;
  int lookahead_steps_ = 1;
  std::uint8_t target_system_ = 0, target_component_ = 1;
  Nanoseconds heartbeat_period_ns_ = 1'000'000'000;
  int poll_ms_ = 1;
  int max_reads_per_wake_ = 64;
  int io_fifo_priority_ = 0;  // SCHED_FIFO priority of the I/O thread; 0 = normal
  std::atomic<int> io_priority_granted_{0};
  bool request_offboard_ = false;
  Nanoseconds offboard_after_ns_ = 1'000'000'000;
  MonotonicClock clock_ = &monotonic_now;

  // The I/O thread and what it shares with step().
  std::unique_ptr<Transport> transport_;
  std::unique_ptr<LoopbackAutopilot> loopback_;  // transport loopback (then no I/O thread)
  Nanoseconds loopback_now_ = 0;
  std::unique_ptr<Encoder> encoder_;
  std::unique_ptr<Inbound> inbound_;
  Parser parser_;
  Mailbox<LinkSnapshot> snapshot_box_;
  std::unique_ptr<SpscRing<Outbound>> outbound_;
  std::thread io_thread_;
  std::atomic<bool> stop_io_{false};
  std::atomic<std::uint64_t> frames_sent_{0};
  std::atomic<std::uint64_t> reads_{0};  // reads handed to the parser (snapshot written after)
  std::atomic<std::uint64_t> send_failures_{0};
  std::atomic<std::uint64_t> read_budget_hits_{0};  // wakes that left datagrams for later
  std::atomic<std::uint64_t> outbound_dropped_{0};
  std::vector<Nanoseconds> latencies_ns_;  // I/O thread only (read after join)
  std::uint64_t heartbeats_sent_ = 0, setpoints_sent_ = 0, offboard_requests_ = 0;
  Nanoseconds stream_start_ns_ = -1, last_setpoint_sent_ns_ = 0, next_heartbeat_ns_ = 0,
              next_offboard_try_ns_ = 0;

  // step() state.
  std::uint64_t state_count_seen_ = 0;
  Nanoseconds last_command_t_ns_ = -1;
  msg::AccelerationCommand last_sent_command_;
  bool have_sent_command_ = false;
  BrakeReason last_reason_ = BrakeReason::kNone;
  std::int64_t braked_[kBrakeReasons] = {};
  std::int64_t brake_events_[kBrakeReasons] = {};
  std::int64_t setpoints_queued_ = 0, states_published_ = 0;
  // The states published, for the plan latency: (visible at, receive time, the
  // autopilot's time of the state), a ring.
  static constexpr int kStateRing = 64;
  struct Published {
    Nanoseconds visible_ns = 0;
    Nanoseconds rx_ns = 0;
    std::uint64_t time_us = 0;
  };
  Published published_[kStateRing] = {};
  int published_next_ = 0;
  LinkSnapshot final_snapshot_;
  bool stopped_ = false;
};

}  // namespace kestrel::mavlink
