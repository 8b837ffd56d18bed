#pragma once
// The `sequence` plugin: plays a recorded depth + pose sequence (models/sequence) into a
// schedule at its recorded times, open loop, for `kestrel replay` (docs/replay.md).
//
// Ports:   output `state`: msg::VehicleState (the recorded body pose, its velocity)
//          output `depth`: msg::DepthFrame (image, the body pose at capture, the
//                  dataset's intrinsics, the mount from sequence.yaml)
//          output `goal`:  msg::Goal (once, at the first job): goal_m, else goal_distance_m
//                  ahead of the first frame's camera, its optical axis levelled
// Params:  plugins/sequence/sequence.yaml (compiled in).
//
// Time: the sequence's time 0 is its first depth frame (the first state of a run folder).
// Each job publishes the newest pose with a time at or before its release (when there is
// a new one) and the newest frame likewise; frames overtaken between two releases are
// counted (sequence.frames_superseded). The state's t_ns and the frame's capture_ns are
// the recorded times, so the MPC's staleness checks see the recording's gaps and brake
// there as in flight. The run ends (outcome sequence_end, exit 0) end_after_s after the
// last frame. The thrust in the state is the recorded one (run folders) or hover.
//
// Real time: configure() reads the whole sequence and allocates the image pool (warnings
// about skipped lines and gaps go to stderr there); step() copies one preallocated image
// into a pool slot and publishes: no allocation, locking or I/O.
#include <memory>

#include "executive/plugin.hpp"
#include "models/sequence/sequence.hpp"
#include "plugins/messages/messages.hpp"

namespace kestrel::sequence {

class SequencePlayer final : public Plugin {
 public:
  void configure(PluginContext& ctx) override;
  void step(const StepContext& ctx) override;
  void report(Report& report) const override;

  const models::RecordedSequence& sequence() const { return sequence_; }

 private:
  msg::VehicleState to_state(const models::SequencePose& p) const;
  void body_pose(const models::SequencePose& p, Eigen::Vector3d& position,
                 Eigen::Quaterniond& orientation) const;

  OutputPort<msg::VehicleState>* state_out_ = nullptr;
  OutputPort<msg::DepthFrame>* depth_out_ = nullptr;
  OutputPort<msg::Goal>* goal_out_ = nullptr;
  models::RecordedSequence sequence_;
  msg::CameraMount mount_;
  Eigen::Quaterniond q_camera_body_ = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond world_rotation_ = Eigen::Quaterniond::Identity();
  msg::Goal goal_;
  Nanoseconds end_ns_ = 0;
  std::unique_ptr<Pool<msg::DepthImage>> pool_;

  std::size_t next_pose_ = 0, next_frame_ = 0;
  bool goal_sent_ = false;
  std::int64_t states_ = 0, frames_ = 0, superseded_ = 0, pool_exhausted_ = 0;
};

}  // namespace kestrel::sequence
