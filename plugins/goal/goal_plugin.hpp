#pragma once
// The `goal` plugin, registered as "goal": a goal that moves along the scene's arc
// (models::GoalArc, the corridor) ahead of the vehicle. Other plugins never include this
// header; it is here for the tests and as the plugin's documentation.
//
// Ports:
//   input  `state`  VehicleState, latest: the vehicle (the estimate the MPC plans from).
//   output `goal`   msg::Goal, every step: the goal point; the MPC's optional `goal` input.
// Each step projects the vehicle onto the arc (its angle about the centre, unwrapped
// across steps, as arc length s_vehicle from the start) and publishes the arc point at
//   s_goal = min(s_end, max(s_goal before, s_vehicle + lead_m))
// (never moving back; s_end = the scene's goal, which stays the reached criterion of the
// collision monitor). Heights interpolate linearly from the start's to the goal's along
// the arc. Without a state yet it publishes the point lead_m along the arc from the start.
// desired_speed_mps = 0 (the MPC keeps its own speed), forward_task = false.
//
// Parameters: plugins/goal/goal.yaml (compiled in); shared scene_file (required; its
// scene must have a goal_arc: ConfigError otherwise).
//
// Real time: configure() loads the scene; step() does arithmetic only (no allocation,
// locking or I/O).
#include <Eigen/Core>

#include "executive/plugin.hpp"
#include "models/scene/scene.hpp"
#include "plugins/messages/messages.hpp"

namespace kestrel::goal {

// The arc of a scene: from the start's angle about the centre to the goal's, in the turn
// direction. Arc length s in metres from the start (at the start's radius).
class ArcPath {
 public:
  ArcPath() = default;
  ArcPath(const models::GoalArc& arc, const Eigen::Vector3d& start, const Eigen::Vector3d& goal);
  double radius_m() const { return radius_m_; }
  double length_m() const { return length_m_; }
  // The point at arc length s (clamped to [0, length]).
  Eigen::Vector3d point(double s_m) const;
  // Signed turn angle of p from the start (in the turn direction), wrapped to (-pi, pi].
  double angle_from_start(const Eigen::Vector3d& p) const;

 private:
  Eigen::Vector2d centre_ = Eigen::Vector2d::Zero();
  double radius_m_ = 0, start_angle_ = 0, sense_ = 1, length_m_ = 0;
  double start_z_ = 0, goal_z_ = 0;
};

class GoalPlugin final : public Plugin {
 public:
  void configure(PluginContext& ctx) override;
  void step(const StepContext& ctx) override;
  void report(Report& report) const override;

  // For tests.
  const ArcPath& path() const { return path_; }
  double goal_arc_m() const { return s_goal_m_; }
  double vehicle_arc_m() const { return s_vehicle_m_; }

 private:
  InputPort<msg::VehicleState>* state_in_ = nullptr;
  OutputPort<msg::Goal>* goal_out_ = nullptr;
  ArcPath path_;
  double lead_m_ = 15.0;
  bool has_angle_ = false;
  double angle_rad_ = 0;  // the vehicle's unwrapped turn angle from the start
  double s_vehicle_m_ = 0;
  double s_goal_m_ = 0;
  std::int64_t published_ = 0;
};

}  // namespace kestrel::goal
