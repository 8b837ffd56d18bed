#pragma once
// The `dynamics` plugin: the simulated vehicle (a plant in the loop), registered as
// "dynamics". Other plugins never include this header (they talk through channels); it is
// here for the tests and as the plugin's documentation.
//
// Ports:
//   input  `command`    AccelerationCommand, latest-value: what the MPC (or a brake) asks
//   output `true_state` VehicleState, every job: the plant's state at the job's deadline
//   output `estimate`   VehicleState, at estimate_rate_hz (200): the true state plus
//                       optional Gaussian position/velocity noise (seeded)
// Parameters: plugins/dynamics/dynamics.yaml (compiled in), with `plant:` =
// models/params/quadrotor.yaml; shared_params scene_file, seed, noise.
//
// Each job integrates the plant from its time to release + period (so the state written
// is the true state at the moment it becomes visible, the job's deadline under LET).
// A command seen at a release is handed to the plant then; the plant adds its latency.
// Before any command arrives the vehicle hovers at the start pose. A command with NaN/inf
// is rejected (the last good one is held), one outside the bounds is clamped; both are
// counted, warned about (rate-limited by the executive) and reported.
// Watchdog: a command older than max_command_age_s at a release counts as none; the plant
// then brakes to a hover on its own (a = -failsafe_brake_kp_per_s v + g e_z, yaw held),
// like an autopilot's offboard-loss failsafe. Each lapse is counted (command_timeouts),
// warned about, and the jobs flown on the failsafe counted (failsafe_jobs).
// step(): no allocation, locking or I/O.
#include <cstdint>
#include <random>

#include "executive/plugin.hpp"
#include "models/quadrotor/quadrotor.hpp"
#include "plugins/messages/messages.hpp"

namespace kestrel::dynamics {

class DynamicsPlugin final : public Plugin {
 public:
  void configure(PluginContext& ctx) override;
  void step(const StepContext& ctx) override;
  void report(Report& report) const override;

  // For tests.
  const models::QuadrotorPlant& plant() const { return *plant_; }
  std::int64_t commands_rejected() const { return rejected_; }
  std::int64_t commands_clamped() const { return clamped_; }
  std::int64_t command_timeouts() const { return timeouts_; }
  std::int64_t failsafe_jobs() const { return failsafe_jobs_; }

 private:
  bool same_as_last_seen(const msg::AccelerationCommand& c) const;
  void apply(Nanoseconds t_ns, const msg::AccelerationCommand& c);
  void fly_failsafe(const StepContext& ctx);
  msg::VehicleState to_message(const models::QuadrotorState& s, Nanoseconds t_ns) const;

  InputPort<msg::AccelerationCommand>* command_in_ = nullptr;
  OutputPort<msg::VehicleState>* true_state_out_ = nullptr;
  OutputPort<msg::VehicleState>* estimate_out_ = nullptr;

  std::unique_ptr<models::QuadrotorPlant> plant_;
  Nanoseconds period_ns_ = 2'000'000;
  Nanoseconds estimate_period_ns_ = 5'000'000;
  Nanoseconds next_estimate_ns_ = 0;
  bool started_ = false;
  Eigen::Vector3d start_m_ = Eigen::Vector3d::Zero();
  double start_yaw_rad_ = 0.0;

  double max_horizontal_ = 10.0, min_vertical_ = 5.0, max_vertical_ = 15.0;
  bool noise_ = false;
  double position_sigma_m_ = 0.0, velocity_sigma_mps_ = 0.0;
  std::mt19937_64 noise_rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};

  bool have_seen_ = false;
  msg::AccelerationCommand last_seen_;  // the raw command last read (to count each once)
  std::int64_t received_ = 0, rejected_ = 0, clamped_ = 0, estimates_ = 0;
  Nanoseconds max_command_age_ns_ = 100'000'000;
  double failsafe_kp_per_s_ = 2.5;
  bool in_failsafe_ = false;
  double failsafe_yaw_rad_ = 0.0;
  std::int64_t clamped_warned_ = 0;
  std::int64_t timeouts_ = 0, failsafe_jobs_ = 0;
};

}  // namespace kestrel::dynamics
