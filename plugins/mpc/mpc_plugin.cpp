// The `mpc` plugin (30 Hz): reads the state estimate, the obstacle snapshot and the goal,
// runs one MpcPlanner step and publishes the first input, the predicted horizon and a
// status. Ports:
//   in  state: msg::VehicleState (latest), obstacles: msg::ObstacleSnapshot (latest),
//       goal: msg::Goal (latest, optional)
//   out command: msg::AccelerationCommand, horizon: msg::PredictedHorizon, status: msg::MpcStatus
// Parameters: plugins/mpc/mpc.yaml; shared params speed_mps, vehicle_radius_m, scene_file.
// Faults it implements (executive/fault.hpp; target: the task): solve_fail (round: the
// 1-based round whose solve fails, 0 = every round) and nonfinite_solution.
// Staleness: a state estimate (t_ns) older than max_state_age_s or an obstacle snapshot
// (capture_ns) older than max_snapshot_age_s at the job's release is not planned from:
// the MPC brakes (fallback stale_state / stale_snapshot, counted and warned).
// The goal: the `goal` port when it has a value; else task param goal_m when set; else the
// scene file's top-level `goal:`; else the default goal_m.
// step() allocates nothing of its own (Ipopt allocates inside each solve, see docs/mpc.md),
// takes no locks and does no I/O (warnings go through the rate-limited Diagnostics).
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "executive/base/error.hpp"
#include "executive/base/json.hpp"
#include "executive/plugin.hpp"
#include "models/obstacle_map/obstacle_map.hpp"
#include "models/scene/scene.hpp"
#include "plugins/messages/messages.hpp"
#include "plugins/mpc/escape.hpp"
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
    case msg::MpcFallback::kStaleSnapshot:
      return "mpc: braking: obstacle snapshot older than max_snapshot_age_s";
    case msg::MpcFallback::kStaleState:
      return "mpc: braking: state estimate older than max_state_age_s";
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
    std::optional<models::Scene> scene_model;
    if (!scene.empty()) scene_model = models::load_scene(scene);
    if (!ctx.params().has("goal_m") && scene_model) goal_ = scene_model->goal;
    planner_ = std::make_unique<MpcPlanner>(settings_);
    solve_fail_ = ctx.fault("solve_fail");
    nonfinite_solution_ = ctx.fault("nonfinite_solution");
    max_snapshot_age_ns_ = from_seconds(settings_.max_snapshot_age_s);
    max_state_age_ns_ = from_seconds(settings_.max_state_age_s);
    configure_escape(params, scene_model ? &*scene_model : nullptr);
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
      if (ctx.release_ns - state->t_ns > max_state_age_ns_) {
        status.fallback = msg::MpcFallback::kStaleState;
      } else if (snap == nullptr || !snap->map) {
        status.fallback = msg::MpcFallback::kNoSnapshot;
      } else if (ctx.release_ns - snap->capture_ns > max_snapshot_age_ns_) {
        status.fallback = msg::MpcFallback::kStaleSnapshot;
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
        planner_->set_faults(faults_for(ctx));
        const EscapePhase phase = escape_step(ctx, *state, source, &goal, &speed);
        status.escape = phase;
        if (phase == EscapePhase::kNoPassage) {
          planner_->reset_warm_start();
          const models::Input b = planner_->fallback_brake(x0_);
          cmd.accel_mps2 = b.head<3>();
          cmd.yaw_rad = b(3);
          cmd.source = msg::CommandSource::kBrake;
          finish_step(ctx, t0, status, cmd);
          return;
        }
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
        const models::Input b = planner_->fallback_brake(x0_);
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
    finish_step(ctx, t0, status, cmd);
  }

  void report(Report& r) const override {
    if (escape_ && escape_log_count_ > 0) {
      r.add("mpc_escape_attempts", static_cast<std::int64_t>(escape_->total_attempts()));
      std::string log = "[";
      for (int i = 0; i < escape_log_count_; ++i) {
        const EscapeLogEntry& e = escape_log_[i];
        char head[64];
        std::snprintf(head, sizeof head,
                      "%s{\"t_s\": %.3f, \"phase\": \"%s\", \"reason\": ", i ? ", " : "", e.t_s,
                      to_string(e.phase));
        log += head;
        log += json::quote(e.reason.data());
        log += "}";
      }
      r.add_json("mpc_escape_log", log + "]");
    }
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
  static constexpr int kMaxEscapeLog = 32;
  struct EscapeLogEntry {
    double t_s = 0;
    EscapePhase phase = EscapePhase::kNone;
    std::array<char, 200> reason{};
  };

  // The scene's ceiling (its bounds' top, less a margin) caps the escape's climbs and the
  // detour's; its course and the speed give the flight's time limit, before which an
  // escape ends in "no passage".
  void configure_escape(const Params& params, const models::Scene* scene) {
    escape_settings_ = load_escape_settings(params);
    escape_ = std::make_unique<StuckEscape>(escape_settings_);
    if (scene != nullptr) {
      escape_->limit_ceiling(scene->bounds.max().z() - 0.5);
      const double course_m = (scene->goal - scene->start).norm();
      escape_->set_time_limit(course_m / settings_.speed_mps *
                                  params.get_positive("escape_flight_limit_factor") +
                              params.get_in_range("escape_flight_limit_margin_s", 0.0, 1e7));
    }
    planner_->set_altitude_limits(escape_->settings().altitude_min_m,
                                  escape_->settings().altitude_max_m);
  }

  // The stuck escape's step: replaces the goal and speed while it runs, logs each phase it
  // starts (diagnostics and the report) and ends the run when no passage is found.
  EscapePhase escape_step(const StepContext& ctx, const msg::VehicleState& state,
                          const ObstacleSource& source, Eigen::Vector3d* goal, double* speed) {
    if (!escape_settings_.enabled) return EscapePhase::kNone;
    bool started = false;
    const double t_s = 1e-9 * static_cast<double>(ctx.release_ns);
    escape_->observe_yaw(state.yaw_rad);
    const EscapePhase phase = escape_->update(t_s, state.position_m, *goal, source, &started);
    if (started) {
      ctx.warn("mpc.escape", escape_->reason());
      if (escape_log_count_ < kMaxEscapeLog) {
        EscapeLogEntry& e = escape_log_[escape_log_count_++];
        e.t_s = t_s;
        e.phase = phase;
        std::snprintf(e.reason.data(), e.reason.size(), "%s", escape_->reason());
      }
      if (phase == EscapePhase::kNoPassage && ctx.run != nullptr) {
        std::snprintf(stop_detail_.data(), stop_detail_.size(), "%s", escape_->reason());
        ctx.run->request_stop("no_passage", 1, stop_detail_.data());
      }
    }
    const bool escaping = phase == EscapePhase::kBackOff || phase == EscapePhase::kAttempt;
    planner_->set_detour(escaping ? false : settings_.detour_enabled);
    planner_->set_repulsion_radius(
        phase == EscapePhase::kAttempt ? escape_settings_.repulsion_radius_m : -1.0);
    if (escaping) {
      planner_->set_look_at(escape_->look_at(*goal));  // on what stopped it, or along a sidestep
      *goal = escape_->target();
      *speed = std::min(*speed, escape_->speed_mps());
    } else {
      planner_->clear_look_at();
    }
    return phase;
  }

  void finish_step(const StepContext& ctx, std::chrono::steady_clock::time_point t0,
                   msg::MpcStatus& status, const msg::AccelerationCommand& cmd) {
    (void)ctx;
    status.solve_ns =
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0)
            .count();
    last_yaw_cmd_ = cmd.yaw_rad;
    command_out_->publish(cmd);
    status_out_->publish(status);
    ++steps_;
    total_iterations_ += status.iterations;
  }

  static void to_model_state(const msg::VehicleState& s, models::State& x) {
    x.segment<3>(models::kPx) = s.position_m;
    x(models::kYaw) = s.yaw_rad;
    x.segment<3>(models::kVx) = s.velocity_mps;
    x.segment<3>(models::kAx) = s.thrust_accel_mps2;
  }

  // The injected faults (executive/fault.hpp) that fire in this job.
  PlanFaults faults_for(const StepContext& ctx) {
    PlanFaults f;
    const auto job = static_cast<std::uint64_t>(ctx.job_index);
    if (solve_fail_ != nullptr && solve_fail_->fires(ctx.release_ns, job))
      f.fail_round = solve_fail_->spec().round == 0 ? -1 : solve_fail_->spec().round;
    if (nonfinite_solution_ != nullptr && nonfinite_solution_->fires(ctx.release_ns, job))
      f.nonfinite_solution = true;
    return f;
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
  FaultTrigger* solve_fail_ = nullptr;
  FaultTrigger* nonfinite_solution_ = nullptr;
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
  Nanoseconds max_snapshot_age_ns_ = 0, max_state_age_ns_ = 0;
  bool warned_once_ = false;
  EscapeSettings escape_settings_;
  std::unique_ptr<StuckEscape> escape_;
  std::array<EscapeLogEntry, kMaxEscapeLog> escape_log_{};
  int escape_log_count_ = 0;
  std::array<char, 200> stop_detail_{};
};

}  // namespace

KESTREL_REGISTER_PLUGIN("mpc", MpcPlugin);
KESTREL_REGISTER_PLUGIN_DEFAULTS("mpc", kestrel_mpc_yaml, "plugins/mpc/mpc.yaml");

}  // namespace kestrel::mpc
