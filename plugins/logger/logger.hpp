#pragma once
// The `logger` plugin: records the flight into the run folder while the run goes.
//
// Inputs (all fifo; each is optional): `true_state` (VehicleState, the plant at 500 Hz),
// `command` (AccelerationCommand), `status` (MpcStatus), `horizon` (PredictedHorizon).
// Outputs: none. Files (docs/file-formats.md, "Run folder"), in PluginContext::run_dir():
//   trajectory.csv  t_s,px,py,pz,qw,qx,qy,qz,vx,vy,vz,ax,ay,az   (every true state)
//   commands.csv    one row per command, joined with the MPC status of the same time
//   horizons.csv    every horizon_every_n-th predicted horizon, one row per step
// With an empty run_dir the logger writes no files and only computes its report.
//
// Real time: step() does no I/O, locking or allocation. It copies records into three
// lock-free SPSC rings (executive/spsc_ring.hpp) that a background writer thread drains every
// writer_period_ms, appending whole lines and flushing after each pass, so a killed run
// leaves files readable up to the last pass. A full ring drops the record and counts it.
//
// Report (summary.json, under the task's name): distance_m, forward_speed_mean_mps,
// forward_speed_std_mps (along start -> goal), max_speed_mps, samples, the last position,
// MPC solve-time median/p99/max, fallback counts by reason, and every drop counter.
#include <array>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "executive/plugin.hpp"
#include "executive/spsc_ring.hpp"
#include "plugins/messages/messages.hpp"

namespace kestrel::logger {

// The CSV headers, for readers and tests.
extern const char kTrajectoryHeader[];
extern const char kCommandsHeader[];
extern const char kHorizonsHeader[];

struct CommandRecord {
  msg::AccelerationCommand command;
  msg::MpcStatus status;
  bool has_status = false;
};

// Running statistics of the flown path (computed in step(), no allocation).
struct FlightStats {
  std::int64_t samples = 0;
  double distance_m = 0.0;
  double forward_mean_mps = 0.0;
  double forward_m2 = 0.0;  // Welford's sum of squared deviations
  double max_speed_mps = 0.0;
  Eigen::Vector3d last_position_m = Eigen::Vector3d::Zero();
  double last_t_s = 0.0;
  void add(const msg::VehicleState& s, const Eigen::Vector3d& forward_unit);
  double forward_std_mps() const;
};

class Logger final : public Plugin {
 public:
  Logger() = default;
  ~Logger() override;
  void configure(PluginContext& ctx) override;
  void step(const StepContext& ctx) override;
  void stop() override;
  void report(Report& report) const override;

  const FlightStats& stats() const { return stats_; }
  const Eigen::Vector3d& forward_unit() const { return forward_unit_; }

 private:
  void writer_loop();
  void drain_once();
  void flush_files();
  void take_command(const msg::AccelerationCommand& c);
  void take_status(const msg::MpcStatus& s);

  InputPort<msg::VehicleState>* true_state_ = nullptr;
  InputPort<msg::AccelerationCommand>* command_ = nullptr;
  InputPort<msg::MpcStatus>* status_ = nullptr;
  InputPort<msg::PredictedHorizon>* horizon_ = nullptr;

  int trajectory_every_n_ = 1;
  int horizon_every_n_ = 30;
  int writer_period_ms_ = 5;
  Eigen::Vector3d forward_unit_ = Eigen::Vector3d::UnitX();

  std::unique_ptr<SpscRing<msg::VehicleState>> trajectory_ring_;
  std::unique_ptr<SpscRing<CommandRecord>> command_ring_;
  std::unique_ptr<SpscRing<msg::PredictedHorizon>> horizon_ring_;
  std::uint64_t dropped_trajectory_ = 0, dropped_commands_ = 0, dropped_horizons_ = 0;
  std::int64_t trajectory_seen_ = 0, horizons_seen_ = 0;

  // A command waits one job for its status (the MPC publishes both at the same deadline,
  // but the two channels are read one after the other).
  std::array<CommandRecord, 8> pending_{};
  std::array<bool, 8> pending_waited_{};
  int pending_count_ = 0;
  std::array<msg::MpcStatus, 8> statuses_{};
  int status_count_ = 0;
  void flush_pending(bool all);

  msg::PredictedHorizon step_horizon_;    // scratch of step() (no 3 KB stack copy)
  msg::PredictedHorizon writer_horizon_;  // scratch of the writer thread
  FlightStats stats_;
  std::vector<double> solve_ms_;  // reserved in configure()
  // Per MpcFallback reason; the last slot counts values outside the enum ("unknown").
  std::array<std::int64_t, static_cast<std::size_t>(msg::MpcFallback::kCount) + 1> fallbacks_{};
  std::int64_t statuses_seen_ = 0;

  std::FILE* trajectory_file_ = nullptr;
  std::FILE* commands_file_ = nullptr;
  std::FILE* horizons_file_ = nullptr;
  std::thread writer_;
  std::atomic<bool> stopping_{false};
  bool stopped_ = false;
  std::int64_t rows_trajectory_ = 0, rows_commands_ = 0, rows_horizons_ = 0;
};

}  // namespace kestrel::logger
