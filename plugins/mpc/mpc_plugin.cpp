// The `mpc` plugin (30 Hz): reads the state estimate, the obstacle snapshot and the goal,
// runs one MpcPlanner step and publishes the first input, the predicted horizon and a
// status. Ports:
//   in  state: msg::VehicleState (latest), obstacles: msg::ObstacleSnapshot (latest),
//       goal: msg::Goal (latest, optional)
//   out command: msg::AccelerationCommand, horizon: msg::PredictedHorizon, status: msg::MpcStatus
// Parameters: plugins/mpc/mpc.yaml; shared params speed_mps, vehicle_radius_m, scene_file.
// The goal: the `goal` port when it has a value; else task param goal_m when set; else the
// scene file's top-level `goal:`; else the default goal_m.
// step() allocates nothing of its own (Ipopt allocates inside each solve, see docs/mpc.md),
// takes no locks and does no I/O (warnings go through the rate-limited Diagnostics).
#include <chrono>
#include <cmath>
#include <memory>
#include <string>

#include "executive/base/error.hpp"
#include "executive/plugin.hpp"
#include "models/obstacle_map/obstacle_map.hpp"
#include "models/scene/scene.hpp"
#include "plugins/messages/messages.hpp"
#include "plugins/mpc/map_source.hpp"
#include "plugins/mpc/mpc_planner.hpp"

extern const char kestrel_mpc_yaml[];  // the embedded plugins/mpc/mpc.yaml

namespace kestrel::mpc {
namespace {

bool finite_state(const msg::VehicleState& s) {
  return s.position_m.allFinite() && s.velocity_mps.allFinite() &&
         s.thrust_accel_mps2.allFinite() && std::isfinite(s.yaw_rad);
}

const char* fallback_message(msg::MpcFallback f) {
  switch (f) {
    case msg::MpcFallback::kBlind: return "mpc: braking: obstacle snapshot is blind";
    case msg::MpcFallback::kSolverFailed: return "mpc: braking: Ipopt failed";
    case msg::MpcFallback::kStillColliding:
      return "mpc: braking: the plan passes closer than radius + d_s";
    case msg::MpcFallback::kBadState: return "mpc: braking: state estimate has NaN/inf";
    case msg::MpcFallback::kNoSnapshot: return "mpc: braking: no obstacle snapshot yet";
    case msg::MpcFallback::kNoState: return "mpc: holding: no state estimate yet";
    case msg::MpcFallback::kNone:
    case msg::MpcFallback::kCount: break;
  }
  return "mpc: ok";
}

class MpcPlugin final : public Plugin {
 public:
  void configure(PluginContext& ctx) override {
    const Params params = Params::overlay(
        Params::overlay_known(mpc_default_params(), ctx.shared_params()), ctx.params());
    settings_ = load_mpc_settings(params);
    goal_ = settings_.goal_m;
    const std::string scene = ctx.shared_params().get_string("scene_file", "");
    if (!ctx.params().has("goal_m") && !scene.empty()) goal_ = models::load_scene(scene).goal;
    planner_ = std::make_unique<MpcPlanner>(settings_);
    state_in_ = &ctx.input<msg::VehicleState>("state");
    obstacles_in_ = &ctx.input<msg::ObstacleSnapshot>("obstacles");
    goal_in_ = &ctx.input<msg::Goal>("goal", Wiring::kOptional);
    command_out_ = &ctx.output<msg::AccelerationCommand>("command");
    horizon_out_ = &ctx.output<msg::PredictedHorizon>("horizon");
    status_out_ = &ctx.output<msg::MpcStatus>("status");
  }

  void step(const StepContext& ctx) override {
    msg::MpcStatus status;
    status.t_ns = ctx.release_ns;
    msg::AccelerationCommand cmd;
    cmd.t_ns = ctx.release_ns;
    const msg::VehicleState* state = state_in_->latest();
    const msg::ObstacleSnapshot* snap = obstacles_in_->latest();
    const auto t0 = std::chrono::steady_clock::now();

    if (state == nullptr) {
      status.fallback = msg::MpcFallback::kNoState;
    } else if (!finite_state(*state)) {
      status.fallback = msg::MpcFallback::kBadState;
    } else {
      to_model_state(*state, x0_);
      if (snap == nullptr || !snap->map) {
        status.fallback = msg::MpcFallback::kNoSnapshot;
      } else if (snap->map->blind()) {
        status.fallback = msg::MpcFallback::kBlind;
      } else {
        Eigen::Vector3d goal = goal_;
        double speed = settings_.speed_mps;
        if (const msg::Goal* g = goal_in_->latest()) {
          goal = g->position_m;
          if (g->desired_speed_mps > 0) speed = g->desired_speed_mps;
          if (g->forward_task) {  // only a heading: a goal far along that direction
            const Eigen::Vector3d d = g->position_m - state->position_m;
            if (d.norm() > 1e-9) goal = state->position_m + d.normalized() * 1e4;
          }
        }
        const MapSource source(snap->map.get());
        planner_->plan(x0_, goal, speed, source, result_);
        status.iterations = result_.iterations;
        status.rounds = result_.rounds;
        status.solver_status = result_.solver_status;
        status.predicted_clearance_m = result_.clearance_m;
        status.fallback = result_.fallback;
      }
    }

    if (status.fallback == msg::MpcFallback::kNone) {
      cmd.accel_mps2 = result_.command.head<3>();
      cmd.yaw_rad = result_.command(3);
      cmd.source = msg::CommandSource::kMpc;
      publish_horizon(ctx.release_ns, result_);
    } else {
      planner_->reset_warm_start();
      if (status.fallback == msg::MpcFallback::kNoState ||
          status.fallback == msg::MpcFallback::kBadState) {
        // No usable state: hover thrust, hold the last commanded yaw.
        cmd.accel_mps2 = Eigen::Vector3d(0, 0, settings_.model.gravity_mps2);
        cmd.yaw_rad = last_yaw_cmd_;
        cmd.source = status.fallback == msg::MpcFallback::kNoState ? msg::CommandSource::kHold
                                                                   : msg::CommandSource::kBrake;
      } else {
        const models::Input b = planner_->brake(x0_);
        cmd.accel_mps2 = b.head<3>();
        cmd.yaw_rad = b(3);
        cmd.source = msg::CommandSource::kBrake;
        if (status.fallback == msg::MpcFallback::kSolverFailed ||
            status.fallback == msg::MpcFallback::kStillColliding)
          publish_horizon(ctx.release_ns, result_);
      }
      warn_rate_limited(ctx, status.fallback);
      ++fallback_count_[static_cast<int>(status.fallback)];
    }
    status.solve_ns =
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0)
            .count();
    last_yaw_cmd_ = cmd.yaw_rad;
    command_out_->publish(cmd);
    status_out_->publish(status);
    ++steps_;
    total_iterations_ += status.iterations;
  }

  void report(Report& r) const override {
    r.add("mpc_steps", steps_);
    r.add("mpc_iterations_total", total_iterations_);
    // > 0: Ipopt's timers are ours (tests/cli/ipopt_timers.cmake checks it in the program).
    r.add("ipopt_interposed_timer_calls",
          static_cast<std::int64_t>(ipopt_interposed_timer_calls()));
    for (int f = 1; f < kFallbackKinds; ++f)  // 0 is kNone
      r.add(std::string("mpc_fallback_") + msg::to_string(static_cast<msg::MpcFallback>(f)),
            fallback_count_[f]);
  }

 private:
  static constexpr int kFallbackKinds = static_cast<int>(msg::MpcFallback::kCount);

  static void to_model_state(const msg::VehicleState& s, models::State& x) {
    x.segment<3>(models::kPx) = s.position_m;
    x(models::kYaw) = s.yaw_rad;
    x.segment<3>(models::kVx) = s.velocity_mps;
    x.segment<3>(models::kAx) = s.thrust_accel_mps2;
  }

  void publish_horizon(Nanoseconds t, const PlanResult& res) {
    msg::PredictedHorizon h;
    h.t_ns = t;
    h.steps = std::min(res.steps, msg::kMaxHorizon);
    for (int k = 0; k <= h.steps; ++k) {
      h.position_m[k] = res.states[k].segment<3>(models::kPx);
      h.velocity_mps[k] = res.states[k].segment<3>(models::kVx);
    }
    horizon_out_->publish(h);
  }

  void warn_rate_limited(const StepContext& ctx, msg::MpcFallback f) {
    const Nanoseconds interval = static_cast<Nanoseconds>(settings_.warning_interval_s * 1e9);
    if (f == last_warned_ && ctx.release_ns - last_warning_ns_ < interval && warned_once_) return;
    warned_once_ = true;
    last_warned_ = f;
    last_warning_ns_ = ctx.release_ns;
    ctx.warn("mpc.fallback", fallback_message(f));
  }

  MpcSettings settings_;
  Eigen::Vector3d goal_ = Eigen::Vector3d::Zero();
  std::unique_ptr<MpcPlanner> planner_;
  InputPort<msg::VehicleState>* state_in_ = nullptr;
  InputPort<msg::ObstacleSnapshot>* obstacles_in_ = nullptr;
  InputPort<msg::Goal>* goal_in_ = nullptr;
  OutputPort<msg::AccelerationCommand>* command_out_ = nullptr;
  OutputPort<msg::PredictedHorizon>* horizon_out_ = nullptr;
  OutputPort<msg::MpcStatus>* status_out_ = nullptr;
  models::State x0_ = models::State::Zero();
  PlanResult result_;
  double last_yaw_cmd_ = 0;
  std::int64_t steps_ = 0;
  std::int64_t total_iterations_ = 0;
  std::int64_t fallback_count_[kFallbackKinds] = {};
  msg::MpcFallback last_warned_ = msg::MpcFallback::kNone;
  Nanoseconds last_warning_ns_ = 0;
  bool warned_once_ = false;
};

}  // namespace

KESTREL_REGISTER_PLUGIN("mpc", MpcPlugin);
KESTREL_REGISTER_PLUGIN_DEFAULTS("mpc", kestrel_mpc_yaml, "plugins/mpc/mpc.yaml");

}  // namespace kestrel::mpc
