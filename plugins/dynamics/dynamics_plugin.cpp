#include "plugins/dynamics/dynamics_plugin.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

extern const char kestrel_dynamics_yaml[];

namespace kestrel::dynamics {
namespace {

// Independent streams from one schedule seed (splitmix64 finaliser).
std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
constexpr std::uint64_t kEstimateNoiseStream = 1;
constexpr std::uint64_t kGustStream = 2;

Params dynamics_defaults() {
  Params defaults = Params::from_text(kestrel_dynamics_yaml, "plugins/dynamics/dynamics.yaml");
  YAML::Node root = defaults.node();  // a handle: this fills `defaults` itself
  root["plant"] = YAML::Load(models::quadrotor_default_yaml());
  return defaults;
}

}  // namespace

void DynamicsPlugin::configure(PluginContext& ctx) {
  const Params p = Params::overlay(Params::overlay_known(dynamics_defaults(), ctx.shared_params()),
                                   ctx.params());
  command_in_ = &ctx.input<msg::AccelerationCommand>("command");
  true_state_out_ = &ctx.output<msg::VehicleState>("true_state");
  estimate_out_ = &ctx.output<msg::VehicleState>("estimate");

  if (ctx.period_ns() <= 0)
    throw ConfigError("task '" + ctx.task_name() + "': dynamics needs a period (rate_hz)");
  period_ns_ = ctx.period_ns();
  const double estimate_rate_hz = p.get_in_range("estimate_rate_hz", 0.1, 1e5);
  estimate_period_ns_ = period_from_rate_hz(estimate_rate_hz);

  max_horizontal_ = p.get_positive("max_horizontal_accel_mps2");
  min_vertical_ = p.get_double("min_vertical_accel_mps2");
  max_vertical_ = p.get_double("max_vertical_accel_mps2");
  if (!(max_vertical_ > min_vertical_))
    p.fail("max_vertical_accel_mps2", "must be > min_vertical_accel_mps2");

  max_command_age_ns_ = from_seconds(p.get_in_range("max_command_age_s", 1e-3, 1e6));
  failsafe_kp_per_s_ = p.get_in_range("failsafe_brake_kp_per_s", 0.0, 100.0);

  const std::string noise = p.get_string("noise");
  if (noise != "none" && noise != "stereo")
    p.fail("noise", "must be \"none\" or \"stereo\" (got \"" + noise + "\")");
  noise_ = p.get_bool("noise_enabled") || noise == "stereo";
  position_sigma_m_ = p.get_in_range("position_noise_sigma_m", 0.0, 100.0);
  velocity_sigma_mps_ = p.get_in_range("velocity_noise_sigma_mps", 0.0, 100.0);
  const std::int64_t seed = p.get_int("seed");
  noise_rng_.seed(derive_seed(static_cast<std::uint64_t>(seed), kEstimateNoiseStream));

  const std::string scene_file = p.get_string("scene_file");
  if (!scene_file.empty()) {
    // Only the two top-level keys; the scene's full loader belongs to models/scene.
    const Params scene = Params::from_file(scene_file, ctx.task_name());
    start_m_ = scene.get_vec3("start");
    start_yaw_rad_ = scene.get_double("start_yaw_rad", 0.0);
    if (!start_m_.allFinite() || !std::isfinite(start_yaw_rad_))
      scene.fail("start", "must be finite");
  } else {
    start_m_ = p.get_vec3("start_m");
    start_yaw_rad_ = p.get_double("start_yaw_rad");
  }

  const models::QuadrotorParams plant_params = models::load_quadrotor_params(p.child("plant"));
  plant_ = std::make_unique<models::QuadrotorPlant>(
      plant_params, derive_seed(static_cast<std::uint64_t>(seed), kGustStream));
  plant_->reset(0, start_m_, start_yaw_rad_);
  started_ = false;
}

bool DynamicsPlugin::same_as_last_seen(const msg::AccelerationCommand& c) const {
  // Bitwise, so a NaN command read again is recognised as the same one (NaN != NaN).
  return c.t_ns == last_seen_.t_ns && c.source == last_seen_.source &&
         std::memcmp(c.accel_mps2.data(), last_seen_.accel_mps2.data(), 3 * sizeof(double)) == 0 &&
         std::memcmp(&c.yaw_rad, &last_seen_.yaw_rad, sizeof(double)) == 0;
}

msg::VehicleState DynamicsPlugin::to_message(const models::QuadrotorState& s,
                                             Nanoseconds t_ns) const {
  msg::VehicleState m;
  m.t_ns = t_ns;
  m.position_m = s.position_m;
  m.orientation = s.orientation;
  m.velocity_mps = s.velocity_mps;
  m.thrust_accel_mps2 = s.thrust_accel_mps2();
  m.angular_velocity_radps = s.angular_velocity_radps;
  m.yaw_rad = s.yaw_rad();
  return m;
}

void DynamicsPlugin::step(const StepContext& ctx) {
  if (!started_) {
    plant_->reset(ctx.release_ns, start_m_, start_yaw_rad_);
    next_estimate_ns_ = ctx.release_ns;
    started_ = true;
  }

  const msg::AccelerationCommand* c = command_in_->latest();
  if (c != nullptr && ctx.release_ns - c->t_ns > max_command_age_ns_) {
    fly_failsafe(ctx);
  } else {
    in_failsafe_ = false;
    if (c != nullptr && !(have_seen_ && same_as_last_seen(*c))) {
      last_seen_ = *c;
      have_seen_ = true;
      ++received_;
      if (!c->accel_mps2.allFinite() || !std::isfinite(c->yaw_rad)) {
        ++rejected_;
        char text[128];
        std::snprintf(
            text, sizeof text,
            "non-finite command rejected, holding the last good one (%lld rejected so far)",
            static_cast<long long>(rejected_));
        ctx.warn("dynamics.command_rejected", text);
      } else {
        apply(ctx.release_ns, *c);
        if (clamped_ > clamped_warned_) {
          clamped_warned_ = clamped_;
          char text[160];
          std::snprintf(text, sizeof text,
                        "command (%.2f, %.2f, %.2f) m/s^2 outside |a_xy| <= %.1f, a_z in [%.1f, "
                        "%.1f]: clamped (%lld so far)",
                        c->accel_mps2.x(), c->accel_mps2.y(), c->accel_mps2.z(), max_horizontal_,
                        min_vertical_, max_vertical_, static_cast<long long>(clamped_));
          ctx.warn("dynamics.command_clamped", text);
        }
      }
    }
  }

  plant_->advance_to(ctx.release_ns + period_ns_);
  const Nanoseconds t = plant_->time_ns();
  const msg::VehicleState truth = to_message(plant_->state(), t);
  true_state_out_->publish(truth);

  if (t >= next_estimate_ns_) {
    msg::VehicleState estimate = truth;
    if (noise_) {
      for (int i = 0; i < 3; ++i) estimate.position_m(i) += position_sigma_m_ * normal_(noise_rng_);
      for (int i = 0; i < 3; ++i)
        estimate.velocity_mps(i) += velocity_sigma_mps_ * normal_(noise_rng_);
    }
    estimate_out_->publish(estimate);
    ++estimates_;
    while (next_estimate_ns_ <= t) next_estimate_ns_ += estimate_period_ns_;
  }
}

// Clamps a command to the bounds (counted) and hands it to the plant.
void DynamicsPlugin::apply(Nanoseconds t_ns, const msg::AccelerationCommand& c) {
  models::QuadrotorCommand q;
  q.accel_mps2 = c.accel_mps2;
  q.yaw_rad = c.yaw_rad;
  bool clamped = false;
  const double horizontal = std::hypot(q.accel_mps2.x(), q.accel_mps2.y());
  if (horizontal > max_horizontal_) {
    q.accel_mps2.x() *= max_horizontal_ / horizontal;
    q.accel_mps2.y() *= max_horizontal_ / horizontal;
    clamped = true;
  }
  if (q.accel_mps2.z() < min_vertical_ || q.accel_mps2.z() > max_vertical_) {
    q.accel_mps2.z() = std::clamp(q.accel_mps2.z(), min_vertical_, max_vertical_);
    clamped = true;
  }
  if (clamped) ++clamped_;
  plant_->command(t_ns, q);
}

// The command is too old: brake to a hover from the plant's own velocity, yaw held.
void DynamicsPlugin::fly_failsafe(const StepContext& ctx) {
  if (!in_failsafe_) {
    in_failsafe_ = true;
    ++timeouts_;
    failsafe_yaw_rad_ = plant_->state().yaw_rad();
    char text[160];
    std::snprintf(text, sizeof text,
                  "command older than max_command_age_s (%.3f s): failsafe brake to hover "
                  "(%lld lapses so far)",
                  to_seconds(max_command_age_ns_), static_cast<long long>(timeouts_));
    ctx.warn("dynamics.command_timeout", text);
  }
  ++failsafe_jobs_;
  msg::AccelerationCommand brake;
  brake.t_ns = ctx.release_ns;
  brake.accel_mps2 = -failsafe_kp_per_s_ * plant_->state().velocity_mps;
  brake.accel_mps2.z() += msg::kGravity_mps2;
  brake.yaw_rad = failsafe_yaw_rad_;
  brake.source = msg::CommandSource::kBrake;
  const std::int64_t clamped_before = clamped_;
  apply(ctx.release_ns, brake);
  clamped_ = clamped_before;  // the failsafe's own saturation is not a bad command
}

void DynamicsPlugin::report(Report& report) const {
  report.add("commands_received", received_);
  report.add("commands_rejected", rejected_);
  report.add("commands_clamped", clamped_);
  report.add("estimates_published", estimates_);
  report.add("command_timeouts", timeouts_);
  report.add("failsafe_jobs", failsafe_jobs_);
  report.add("estimate_noise", std::string(noise_ ? "on" : "off"));
  if (plant_) report.add("plant_time_s", to_seconds(plant_->time_ns()));
}

KESTREL_REGISTER_PLUGIN("dynamics", DynamicsPlugin);
KESTREL_REGISTER_PLUGIN_DEFAULTS("dynamics", kestrel_dynamics_yaml,
                                 "plugins/dynamics/dynamics.yaml");
KESTREL_REGISTER_NESTED_PLUGIN_DEFAULTS("dynamics", "plant", models::quadrotor_default_yaml(),
                                        "models/params/quadrotor.yaml");

}  // namespace kestrel::dynamics
