#pragma once
// The `ros` plugin: Kestrel as a ROS 1 node beside a depth-camera driver and MAVROS
// (docs/ros.md). The ROS side (plugins/ros/ros_link.hpp) spins on its own non-realtime
// thread; this task only reads and writes the lock-free buffers between them.
//
// Ports:   output `state`:     msg::VehicleState  (from nav_msgs/Odometry or Pose+Twist)
//          output `depth`:     msg::DepthFrame    (sensor_msgs/Image, the pose at capture)
//          input  `command`:   msg::AccelerationCommand  (the MPC's)
//          input  `horizon`:   msg::PredictedHorizon     (-> nav_msgs/Path, the setpoint)
//          input  `obstacles`: msg::ObstacleSnapshot     (-> MarkerArray; optional)
// Params:  plugins/ros/ros.yaml (compiled in); shared: vehicle_radius_m.
//
// Every job sends ONE setpoint (mavros_msgs/PositionTarget): the MPC's plan when odometry,
// depth and the command are fresh and finite, else a brake (velocity zero, yaw held) with
// its reason counted and warned (decide_setpoint in ros_types.hpp). Times: messages are
// stamped with CLOCK_MONOTONIC on receipt and mapped into the executive's time at the first
// job, so the schedule must run with `clock: real` (under `sim` the ages mean nothing).
// With stop_after_silence_s > 0 the task ends the run once odometry has been silent that
// long (replays, tests).
//
// Real time: configure() starts the node and allocates every buffer (images at
// max_image_* size, the image pool); step() copies, converts and pushes — no allocation,
// locking, I/O or ROS call.
#include <array>
#include <memory>

#include "executive/plugin.hpp"
#include "plugins/messages/messages.hpp"
#include "plugins/ros/ros_link.hpp"

namespace kestrel::ros {

class RosPlugin final : public Plugin {
 public:
  void configure(PluginContext& ctx) override;
  void step(const StepContext& ctx) override;
  void stop() override;
  void report(Report& report) const override;

 private:
  void forward_depth(const StepContext& ctx, std::int64_t now_mono);
  void post_visualisation(const msg::VehicleState& state);

  OutputPort<msg::VehicleState>* state_out_ = nullptr;
  OutputPort<msg::DepthFrame>* depth_out_ = nullptr;
  msg::CameraMount camera_mount_;  // ros.yaml: body <- camera optical frame
  InputPort<msg::AccelerationCommand>* command_in_ = nullptr;
  InputPort<msg::PredictedHorizon>* horizon_in_ = nullptr;
  InputPort<msg::ObstacleSnapshot>* obstacles_in_ = nullptr;

  std::unique_ptr<RosLink> link_;
  std::unique_ptr<Pool<msg::DepthImage>> pool_;
  SafetyLimits limits_;
  std::int64_t stop_after_silence_ns_ = 0;  // 0: never
  int max_marker_points_ = 2000;
  std::unique_ptr<Visualisation> visual_;  // big: kept off the stack

  bool started_ = false;
  std::int64_t mono_minus_logical_ns_ = 0;  // CLOCK_MONOTONIC - executive time
  std::int64_t last_depth_mono_ns_ = -1;
  msg::VehicleState last_state_;
  bool have_state_ = false;
  msg::PredictedHorizon horizon_;  // the newest, matched to the command by t_ns
  bool have_horizon_ = false;

  std::array<std::int64_t, static_cast<int>(BrakeReason::kCount)> brakes_{};
  std::int64_t setpoints_ = 0, tracking_ = 0, states_ = 0, frames_ = 0, pool_exhausted_ = 0;
};

}  // namespace kestrel::ros
