#include "plugins/collision_monitor/collision_monitor.hpp"

#include <cmath>
#include <cstdio>

#include "executive/base/input_limits.hpp"

extern const char kestrel_collision_monitor_yaml[];

namespace kestrel::collision_monitor {

void CollisionMonitorPlugin::configure(PluginContext& ctx) {
  const Params defaults =
      Params::from_text(kestrel_collision_monitor_yaml,
                        "plugins/collision_monitor/collision_monitor.yaml", ctx.task_name());
  const Params p =
      Params::overlay(Params::overlay_known(defaults, ctx.shared_params()), ctx.params());
  state_in_ = &ctx.input<msg::VehicleState>("state");

  const std::string scene_file = p.get_string("scene_file");
  if (scene_file.empty())
    p.fail("scene_file",
           "the collision monitor needs the scene: set shared_params.scene_file (kestrel run "
           "--scene)");
  scene_ = models::load_scene(scene_file);
  world_ = std::make_unique<models::CollisionWorld>(scene_);

  radius_m_ = p.get_in_range("vehicle_radius_m", 0.0, 100.0);
  goal_radius_m_ = p.get_positive("goal_radius_m");
  // One nearest body is all the monitor reports; the sweep keeps contacts exact anyway.
  sweep_ = std::make_unique<models::ClearanceSweep>(*world_, radius_m_, 1);

  double timeout_s = p.get_in_range("timeout_s", 0.0, 1e7);
  if (timeout_s == 0.0) {
    const double speed = p.get_positive("speed_mps");
    const double course_m = (scene_.goal - scene_.start).norm();
    timeout_s = course_m / speed * p.get_positive("timeout_factor") +
                p.get_in_range("timeout_margin_s", 0.0, 1e7);
  }
  timeout_ns_ = static_cast<Nanoseconds>(std::llround(timeout_s * 1e9));

  sweep_->reset();
  has_previous_ = false;
  states_ = 0;
  unchecked_states_ = 0;
  contact_ = Contact{};
  outcome_ = "";
}

void CollisionMonitorPlugin::stop_once(const StepContext& ctx, const char* name, int exit_code) {
  if (outcome_[0] != '\0') return;
  outcome_ = name;
  outcome_ns_ = ctx.release_ns;
  if (ctx.run != nullptr) ctx.run->request_stop(name, exit_code, detail_.data());
}

void CollisionMonitorPlugin::check(const msg::VehicleState& s, const StepContext& ctx) {
  // FCL's answers are meaningless this far out (a position of 1e20 gave a false contact):
  // such a state is not swept, and the run ends as diverged.
  if (!(s.position_m.cwiseAbs().maxCoeff() <= kMaxCoordinateM)) {
    if (unchecked_states_++ == 0) {
      unchecked_t_ns_ = s.t_ns;
      unchecked_position_m_ = s.position_m;
      std::snprintf(detail_.data(), detail_.size(),
                    "vehicle position (%.6g, %.6g, %.6g) at t = %.3f s is not finite or beyond "
                    "+-%.0e m: the state cannot be checked",
                    s.position_m.x(), s.position_m.y(), s.position_m.z(),
                    1e-9 * static_cast<double>(s.t_ns), kMaxCoordinateM);
      stop_once(ctx, "diverged", 1);
    }
    return;
  }
  const models::SweepStep step = sweep_->add_sample(s.position_m);
  const Nanoseconds t_prev = has_previous_ ? previous_.t_ns : s.t_ns;
  if (sweep_->has_minimum() && sweep_->minimum().sample == states_)
    min_t_ns_ = t_prev + static_cast<Nanoseconds>(std::llround(
                             sweep_->minimum().fraction * static_cast<double>(s.t_ns - t_prev)));
  if (states_ == 0) first_t_ns_ = s.t_ns;
  ++states_;
  last_t_ns_ = s.t_ns;

  if (step.contact && !contact_.happened) {
    // Locate the first touch on this segment (the earliest over the bodies in contact).
    const int count = step.contact_count;
    int first_body = step.contacts[0].body;
    double first_u = 1.0;
    double depth = step.deepest.distance_m;
    const Eigen::Vector3d a = has_previous_ ? previous_.position_m : s.position_m;
    for (int i = 0; i < count; ++i) {
      const int body = step.contacts[i].body;  // copied: the call below reuses the probe
      const double u =
          has_previous_ ? models::first_contact_fraction(*world_, body, a, s.position_m, radius_m_)
                        : 0.0;
      if (u < first_u || i == 0) {
        first_u = u;
        first_body = body;
      }
    }
    contact_.happened = true;
    contact_.body = first_body;
    contact_.depth_m = depth;
    contact_.position_m = a + first_u * (s.position_m - a);
    contact_.t_ns = t_prev + static_cast<Nanoseconds>(
                                 std::llround(first_u * static_cast<double>(s.t_ns - t_prev)));
    const int index = world_->body_scene_index(first_body);
    char when[kEventTimeChars];
    std::snprintf(detail_.data(), detail_.size(), "contact with %s %d at %s, (%.2f, %.2f, %.2f)",
                  world_->body_kind(first_body), index,
                  format_event_time(contact_.t_ns - first_t_ns_, contact_.t_ns, when, sizeof when),
                  contact_.position_m.x(), contact_.position_m.y(), contact_.position_m.z());
    stop_once(ctx, "collision", 1);
  }
  if (!contact_.happened && outcome_[0] == '\0' &&
      (s.position_m - scene_.goal).norm() <= goal_radius_m_) {
    char when[kEventTimeChars];
    std::snprintf(detail_.data(), detail_.size(), "within %.1f m of the goal at %s", goal_radius_m_,
                  format_event_time(s.t_ns - first_t_ns_, s.t_ns, when, sizeof when));
    stop_once(ctx, "reached", 0);
  }
  previous_ = s;
  has_previous_ = true;
}

void CollisionMonitorPlugin::step(const StepContext& ctx) {
  msg::VehicleState s;
  while (state_in_->pop(s)) check(s, ctx);
  if (outcome_[0] == '\0' && ctx.release_ns >= timeout_ns_) {
    char when[kShownSecondsChars];
    std::snprintf(detail_.data(), detail_.size(), "goal not reached after %s s",
                  format_shown_seconds(timeout_ns_, when, sizeof when));
    stop_once(ctx, "timeout", 1);
  }
}

std::string CollisionMonitorPlugin::body_label(int body) const {
  if (body < 0) return "";
  const int index = world_->body_scene_index(body);
  if (index == models::kGroundSceneIndex) return "ground";
  return std::string(world_->body_kind(body)) + " " + std::to_string(index);
}

void CollisionMonitorPlugin::report(Report& report) const {
  const auto vec = [](const Eigen::Vector3d& v) {
    char buf[128];
    std::snprintf(buf, sizeof buf, "[%.6g, %.6g, %.6g]", v.x(), v.y(), v.z());
    return std::string(buf);
  };
  report.add("outcome", std::string(outcome_[0] != '\0' ? outcome_ : "none"));
  if (outcome_[0] != '\0') {
    report.add("outcome_t_s", 1e-9 * static_cast<double>(outcome_ns_));
    report.add("outcome_detail", std::string(detail_.data()));
  }
  report.add("vehicle_radius_m", radius_m_);
  report.add("states_checked", states_);
  report.add("distance_flown_m", sweep_->path_length_m());
  report.add("fcl_queries", sweep_->queries());
  report.add("timeout_s", timeout_s());
  if (sweep_->has_minimum() && states_ > 0) {
    const models::BodyApproach& m = sweep_->minimum();
    report.add("min_clearance_m", m.distance_m);
    report.add("min_clearance_t_s", 1e-9 * static_cast<double>(min_t_ns_));
    report.add_json("min_clearance_position_m", vec(m.center_m));
    report.add("min_clearance_obstacle", body_label(m.body));
  }
  report.add("unchecked_states", unchecked_states_);
  if (unchecked_states_ > 0) {
    report.add("first_unchecked_t_s", 1e-9 * static_cast<double>(unchecked_t_ns_));
    report.add_json("first_unchecked_position_m", vec(unchecked_position_m_));
  }
  report.add("contact", static_cast<std::int64_t>(contact_.happened ? 1 : 0));
  if (contact_.happened) {
    report.add("contact_t_s", 1e-9 * static_cast<double>(contact_.t_ns));
    report.add_json("contact_position_m", vec(contact_.position_m));
    report.add("contact_obstacle", body_label(contact_.body));
    report.add("contact_depth_m", contact_.depth_m);
  }
}

KESTREL_REGISTER_PLUGIN("collision_monitor", CollisionMonitorPlugin);
KESTREL_REGISTER_PLUGIN_DEFAULTS("collision_monitor", kestrel_collision_monitor_yaml,
                                 "plugins/collision_monitor/collision_monitor.yaml");

}  // namespace kestrel::collision_monitor
