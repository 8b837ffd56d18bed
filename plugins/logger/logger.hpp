#pragma once
// The `logger` plugin: records the flight into the run folder while the run goes.
//
// Inputs (each is optional): `true_state` (VehicleState, the plant at 500 Hz), `command`
// (AccelerationCommand), `status` (MpcStatus), `horizon` (PredictedHorizon), all fifo;
// `obstacles` (ObstacleSnapshot) and `depth` (DepthFrame), latest.
// Outputs: none. Files (docs/file-formats.md, "Run folder"), in PluginContext::run_dir():
//   trajectory.csv  t_s,px,py,pz,qw,qx,qy,qz,vx,vy,vz,ax,ay,az   (every true state)
//   commands.csv    one row per command, joined with the MPC status of the same time
//   horizons.csv    every horizon_every_n-th predicted horizon, one row per step
//   points.bin      every points_every_n-th obstacle map: its current frame's obstacle
//                   points and its edge points, each evenly decimated to at most
//                   points_max_obstacle / points_max_edge (models/run_log/run_log.hpp);
//                   created at the first map
//   depth.bin       every depth_every_n-th depth image (0: none), every depth_stride_px-th
//                   pixel, in millimetres; created at the first image
// With an empty run_dir the logger writes no files and only computes its report.
//
// Real time: step() does no I/O, locking or allocation. It copies records into lock-free
// SPSC rings (executive/spsc_ring.hpp), the points and depth images into slots preallocated
// in configure() (SlotExchange below), which a background writer thread drains every
// writer_period_ms, appending whole lines / records and flushing after each pass, so a
// killed run leaves files readable up to the last pass. A full ring (no free slot) drops
// the record and counts it.
//
// Report (summary.json, under the task's name): distance_m, forward_speed_mean_mps,
// forward_speed_std_mps (along start -> goal), max_speed_mps, samples, the last position,
// MPC solve-time median/p99/max, fallback counts by reason, the point and depth frames
// written, and every drop counter.
#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "executive/plugin.hpp"
#include "executive/spsc_ring.hpp"
#include "models/run_log/run_log.hpp"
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

// A fixed set of preallocated records handed from step() to the writer thread without a
// copy of the payload: `free` holds the indices of unused slots (the writer gives them
// back), `filled` those step() has written. Each ring has one producer and one consumer.
template <typename Slot>
class SlotExchange {
 public:
  // Configure time: `slots` records, each prepared by reserve(slot) (sizes its buffers).
  template <typename Reserve>
  void init(std::size_t slots, Reserve&& reserve) {
    slots_.resize(slots);
    for (auto& s : slots_) reserve(s);
    const std::size_t capacity = std::bit_ceil(std::max<std::size_t>(slots, 1));
    free_ = std::make_unique<SpscRing<std::uint32_t>>(capacity);
    filled_ = std::make_unique<SpscRing<std::uint32_t>>(capacity);
    for (std::uint32_t i = 0; i < slots; ++i) free_->try_push(i);
  }
  bool ready() const { return free_ != nullptr; }
  // step(): a free slot to fill, or nullptr when the writer holds every one.
  Slot* acquire(std::uint32_t& index) {
    return free_ != nullptr && free_->try_pop(index) ? &slots_[index] : nullptr;
  }
  void publish(std::uint32_t index) { filled_->try_push(index); }  // never full
  // Writer: the oldest filled slot, or nullptr; give it back with release().
  Slot* next_filled(std::uint32_t& index) {
    return filled_ != nullptr && filled_->try_pop(index) ? &slots_[index] : nullptr;
  }
  void release(std::uint32_t index) { free_->try_push(index); }  // never full

 private:
  std::vector<Slot> slots_;
  std::unique_ptr<SpscRing<std::uint32_t>> free_, filled_;
};

struct PointSlot {
  models::PointFrameHeader header;
  std::vector<Eigen::Vector3f> points;  // obstacle points, then edge points; sized once
};
struct DepthSlot {
  models::DepthFrameHeader header;
  std::vector<std::uint16_t> depth_mm;  // sized once (depth_max_pixels)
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
  void take_obstacles(const msg::ObstacleSnapshot& snapshot);
  void take_depth(const msg::DepthFrame& frame);
  void write_points(const PointSlot& slot);
  void write_depth(const DepthSlot& slot);

  InputPort<msg::VehicleState>* true_state_ = nullptr;
  InputPort<msg::AccelerationCommand>* command_ = nullptr;
  InputPort<msg::MpcStatus>* status_ = nullptr;
  InputPort<msg::PredictedHorizon>* horizon_ = nullptr;
  InputPort<msg::ObstacleSnapshot>* obstacles_ = nullptr;
  InputPort<msg::DepthFrame>* depth_ = nullptr;

  int trajectory_every_n_ = 1;
  int horizon_every_n_ = 30;
  int writer_period_ms_ = 5;
  int points_every_n_ = 1, depth_every_n_ = 0, depth_stride_px_ = 2;
  std::size_t points_max_obstacle_ = 0, points_max_edge_ = 0, depth_max_pixels_ = 0;
  Eigen::Vector3d forward_unit_ = Eigen::Vector3d::UnitX();

  std::unique_ptr<SpscRing<msg::VehicleState>> trajectory_ring_;
  std::unique_ptr<SpscRing<CommandRecord>> command_ring_;
  std::unique_ptr<SpscRing<msg::PredictedHorizon>> horizon_ring_;
  std::uint64_t dropped_trajectory_ = 0, dropped_commands_ = 0, dropped_horizons_ = 0;
  std::int64_t trajectory_seen_ = 0, horizons_seen_ = 0;
  SlotExchange<PointSlot> point_slots_;
  SlotExchange<DepthSlot> depth_slots_;
  std::int64_t maps_seen_ = 0, depth_seen_ = 0;
  std::uint64_t dropped_point_frames_ = 0, dropped_depth_frames_ = 0, depth_too_large_ = 0;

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
  std::string run_dir_;
  std::FILE* points_file_ = nullptr;  // opened by the writer at the first record
  std::FILE* depth_file_ = nullptr;
  std::int64_t file_errors_ = 0;  // points.bin / depth.bin that could not be opened
  std::thread writer_;
  std::atomic<bool> stopping_{false};
  bool stopped_ = false;
  std::int64_t rows_trajectory_ = 0, rows_commands_ = 0, rows_horizons_ = 0;
  std::int64_t point_frames_written_ = 0, depth_frames_written_ = 0;
};

}  // namespace kestrel::logger
