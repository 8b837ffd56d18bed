#pragma once
// The `collision_monitor` plugin, registered as "collision_monitor": ends a flight by its
// outcome. Other plugins never include this header; it is here for the tests and as the
// plugin's documentation.
//
// Ports:
//   input `state`  VehicleState, fifo: the plant's TRUE state, every plant step (500 Hz).
// No outputs. Each state is checked against the scene: the vehicle sphere (radius
// shared vehicle_radius_m, 0.1 m) swept from the previous state as a capsule, FCL distance
// to every body that could be in contact (models/collision ClearanceSweep: exact contacts
// and minimum clearance, far bodies skipped by a distance lower bound).
//   contact                         -> request_stop("collision", 1, detail)
//   within goal_radius_m (5) of the scene goal, no contact -> request_stop("reached", 0, ...)
//   release >= timeout              -> request_stop("timeout", 1, ...)
//   a position not finite or beyond +-1e6 m (executive/base/input_limits.hpp), where FCL's
//   answers mean nothing          -> request_stop("diverged", 1, ...); such states are
//                                    counted (unchecked_states), never swept
// A stop is requested once; states after it are still swept (the clearance report covers
// the whole run).
//
// Parameters: plugins/collision_monitor/collision_monitor.yaml (compiled in); shared
// scene_file (required; loaded with models::load_scene), vehicle_radius_m, speed_mps.
//
// Real time: configure() loads the scene, builds the FCL objects and reserves every
// buffer. step() makes no allocation of its own, no locking and no I/O, BUT the FCL
// distance queries it makes allocate internally (GJK simplices, BVH traversal for
// meshes): bench/bench_verify.cpp measures the per-state work (figures in docs/verify.md).
// On the first contact it spends more queries locating the contact instant.
//
// Report (summary.json): outcome, outcome_t_s, min_clearance_m with its time, position
// and obstacle, contact time/position/obstacle/depth, distance_flown_m, states_checked,
// fcl_queries, unchecked_states (with the first one's time and position).
#include <array>
#include <memory>
#include <string>

#include "executive/base/time_format.hpp"
#include "executive/plugin.hpp"
#include "models/collision/clearance_sweep.hpp"
#include "models/collision/collision_world.hpp"
#include "models/scene/scene.hpp"
#include "plugins/messages/messages.hpp"

namespace kestrel::collision_monitor {

class CollisionMonitorPlugin final : public Plugin {
 public:
  void configure(PluginContext& ctx) override;
  void step(const StepContext& ctx) override;
  void report(Report& report) const override;

  // For tests.
  const char* outcome() const { return outcome_; }  // "" while running
  bool in_contact() const { return contact_.happened; }
  double min_clearance_m() const {
    return sweep_->has_minimum() ? sweep_->minimum().distance_m : 1e300;
  }
  double timeout_s() const { return 1e-9 * static_cast<double>(timeout_ns_); }
  double distance_flown_m() const { return sweep_->path_length_m(); }
  std::int64_t states_checked() const { return states_; }
  std::int64_t unchecked_states() const { return unchecked_states_; }

 private:
  struct Contact {
    bool happened = false;
    Nanoseconds t_ns = 0;
    Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
    int body = -1;
    double depth_m = 0.0;  // signed distance on the contact segment (<= 0)
  };
  void check(const msg::VehicleState& s, const StepContext& ctx);
  void stop_once(const StepContext& ctx, const char* name, int exit_code);
  std::string body_label(int body) const;

  InputPort<msg::VehicleState>* state_in_ = nullptr;
  models::Scene scene_;
  std::unique_ptr<models::CollisionWorld> world_;
  std::unique_ptr<models::ClearanceSweep> sweep_;
  double radius_m_ = 0.1;
  double goal_radius_m_ = 5.0;
  Nanoseconds timeout_ns_ = 0;

  bool has_previous_ = false;
  msg::VehicleState previous_;
  std::int64_t states_ = 0;
  std::int64_t unchecked_states_ = 0;  // not finite or beyond the coordinate limit
  Nanoseconds unchecked_t_ns_ = 0;
  Eigen::Vector3d unchecked_position_m_ = Eigen::Vector3d::Zero();
  Nanoseconds min_t_ns_ = 0;  // time of the minimum clearance
  Nanoseconds last_t_ns_ = 0;
  Nanoseconds first_t_ns_ = 0;  // the first state's: times are shown relative to it too
  Contact contact_;
  const char* outcome_ = "";
  Nanoseconds outcome_ns_ = 0;
  std::array<char, 256> detail_{};  // request_stop's detail: lives as long as the plugin
};

}  // namespace kestrel::collision_monitor
