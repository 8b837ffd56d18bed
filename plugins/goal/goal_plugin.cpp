#include "plugins/goal/goal_plugin.hpp"

#include <algorithm>
#include <cmath>

#include "models/point_mass/point_mass.hpp"

extern const char kestrel_goal_yaml[];

namespace kestrel::goal {
using models::wrap_angle;  // (-pi, pi]

ArcPath::ArcPath(const models::GoalArc& arc, const Eigen::Vector3d& start,
                 const Eigen::Vector3d& goal)
    : centre_(arc.center_m),
      sense_(arc.counterclockwise ? 1.0 : -1.0),
      start_z_(start.z()),
      goal_z_(goal.z()) {
  const Eigen::Vector2d a = start.head<2>() - centre_, b = goal.head<2>() - centre_;
  radius_m_ = a.norm();
  start_angle_ = std::atan2(a.y(), a.x());
  // Turn angle start -> goal in the turn direction, in (0, 2 pi].
  double turn = sense_ * (std::atan2(b.y(), b.x()) - start_angle_);
  turn = std::fmod(turn, 2 * M_PI);
  if (turn <= 1e-12) turn += 2 * M_PI;
  length_m_ = radius_m_ * turn;
}

Eigen::Vector3d ArcPath::point(double s_m) const {
  const double s = std::clamp(s_m, 0.0, length_m_);
  const double th = start_angle_ + sense_ * s / radius_m_;
  const double f = length_m_ > 0 ? s / length_m_ : 1.0;
  return {centre_.x() + radius_m_ * std::cos(th), centre_.y() + radius_m_ * std::sin(th),
          start_z_ + f * (goal_z_ - start_z_)};
}

double ArcPath::angle_from_start(const Eigen::Vector3d& p) const {
  const Eigen::Vector2d d = p.head<2>() - centre_;
  return wrap_angle(sense_ * (std::atan2(d.y(), d.x()) - start_angle_));
}

void GoalPlugin::configure(PluginContext& ctx) {
  const Params defaults = Params::from_text(kestrel_goal_yaml, "plugins/goal/goal.yaml");
  const Params p =
      Params::overlay(Params::overlay_known(defaults, ctx.shared_params()), ctx.params());
  lead_m_ = p.get_positive("lead_m");
  const std::string scene_file = p.get_string("scene_file");
  if (scene_file.empty())
    p.fail("scene_file", "the goal task needs a scene with a goal_arc (shared_params scene_file)");
  const models::Scene scene = models::load_scene(scene_file);
  if (!scene.goal_arc)
    p.fail("scene_file",
           scene_file + ": the scene has no goal_arc (the goal task moves the goal along it)");
  path_ = ArcPath(*scene.goal_arc, scene.start, scene.goal);
  s_goal_m_ = std::min(lead_m_, path_.length_m());
  state_in_ = &ctx.input<msg::VehicleState>("state");
  goal_out_ = &ctx.output<msg::Goal>("goal");
}

void GoalPlugin::step(const StepContext&) {
  if (const msg::VehicleState* s = state_in_->latest()) {
    const double a = path_.angle_from_start(s->position_m);
    // Unwrap: the vehicle moves far less than half a turn between two steps.
    angle_rad_ = has_angle_ ? angle_rad_ + wrap_angle(a - wrap_angle(angle_rad_)) : a;
    has_angle_ = true;
    s_vehicle_m_ = path_.radius_m() * angle_rad_;
    s_goal_m_ = std::min(path_.length_m(), std::max(s_goal_m_, s_vehicle_m_ + lead_m_));
  }
  msg::Goal g;
  g.position_m = path_.point(s_goal_m_);
  goal_out_->publish(g);
  ++published_;
}

void GoalPlugin::report(Report& report) const {
  report.add("goal.published", published_);
  report.add("goal.arc_radius_m", path_.radius_m());
  report.add("goal.arc_length_m", path_.length_m());
  report.add("goal.final_goal_arc_m", s_goal_m_);
  report.add("goal.final_vehicle_arc_m", s_vehicle_m_);
}

KESTREL_REGISTER_PLUGIN("goal", GoalPlugin);
KESTREL_REGISTER_PLUGIN_DEFAULTS("goal", kestrel_goal_yaml, "plugins/goal/goal.yaml");

}  // namespace kestrel::goal
