#include "plugins/mpc/mpc_settings.hpp"

#include <string>

extern const char kestrel_mpc_yaml[];

namespace kestrel::mpc {

const char* mpc_default_yaml() { return kestrel_mpc_yaml; }

Params mpc_default_params() { return Params::from_text(kestrel_mpc_yaml, "plugins/mpc/mpc.yaml"); }

namespace {
Eigen::Vector3d nonnegative_vec3(const Params& p, const std::string& key) {
  const Eigen::Vector3d v = p.get_vec3(key);
  for (int i = 0; i < 3; ++i)
    if (!(v(i) >= 0)) p.fail(key, "every entry must be >= 0 (got " + std::to_string(v(i)) + ")");
  return v;
}
double nonnegative(const Params& p, const std::string& key) {
  const double v = p.get_double(key);
  if (!(v >= 0)) p.fail(key, "must be >= 0 (got " + std::to_string(v) + ")");
  return v;
}
}  // namespace

MpcSettings load_mpc_settings(const Params& p) {
  MpcSettings s;
  s.horizon_s = p.get_positive("horizon_s");
  s.dt_s = p.get_positive("dt_s");
  s.rk4_substeps = static_cast<int>(p.get_in_range("rk4_substeps", 1, 100));
  s.input_block_steps = static_cast<int>(p.get_in_range("input_block_steps", 1, kMaxStages));
  if (s.stages() < 2 || s.stages() > kMaxStages)
    p.fail("horizon_s", "horizon_s / dt_s must give 2.." + std::to_string(kMaxStages) +
                            " stages (got " + std::to_string(s.stages()) + ")");
  s.goal_m = p.get_vec3("goal_m");
  s.speed_mps = p.get_positive("speed_mps");
  s.vehicle_radius_m = nonnegative(p, "vehicle_radius_m");
  s.safe_distance_m = nonnegative(p, "safe_distance_m");
  s.edge_adjustment = p.get_bool("edge_adjustment");
  s.nearest_count = static_cast<int>(p.get_in_range("nearest_count", 0, kMaxNearest));
  s.max_rounds = static_cast<int>(p.get_in_range("max_rounds", 1, 20));
  s.step_iterations_max = static_cast<int>(p.get_in_range("step_iterations_max", 0, 100000));
  s.requery_tolerance_m = nonnegative(p, "requery_tolerance_m");

  s.waypoint_position_weight = nonnegative_vec3(p, "waypoint_position_weight");
  s.waypoint_yaw_weight = nonnegative(p, "waypoint_yaw_weight");
  s.waypoint_velocity_weight = nonnegative_vec3(p, "waypoint_velocity_weight");
  s.waypoint_accel_weight = nonnegative_vec3(p, "waypoint_accel_weight");
  s.goal_position_weight = nonnegative_vec3(p, "goal_position_weight");
  if (s.goal_position_weight(0) != s.goal_position_weight(1))
    p.fail("goal_position_weight",
           "x and y weights must be equal (the terminal cost is in world axes)");
  s.goal_yaw_weight = nonnegative(p, "goal_yaw_weight");
  s.goal_velocity_weight = nonnegative_vec3(p, "goal_velocity_weight");
  const auto iw = p.get_doubles("input_weight");
  if (iw.size() != 4) p.fail("input_weight", "needs 4 entries (a_x, a_y, a_z, yaw)");
  for (int i = 0; i < 4; ++i) {
    if (!(iw[i] > 0))
      p.fail("input_weight", "every entry must be > 0 (keeps the NLP strictly convex in u)");
    s.input_weight(i) = iw[i];
  }

  s.collision_weight = nonnegative(p, "collision_weight");
  s.collision_beta_per_m = p.get_positive("collision_beta_per_m");
  s.repulsion_radius_m = nonnegative(p, "repulsion_radius_m");
  s.collision_speed_smoothing_mps = p.get_positive("collision_speed_smoothing_mps");

  s.accel_xy_max_mps2 = p.get_positive("accel_xy_max_mps2");
  s.accel_z_min_mps2 = p.get_double("accel_z_min_mps2");
  s.accel_z_max_mps2 = p.get_double("accel_z_max_mps2");
  if (!(s.accel_z_max_mps2 > s.accel_z_min_mps2))
    p.fail("accel_z_max_mps2", "must be > accel_z_min_mps2");
  s.exact_xy_bound = p.get_bool("exact_xy_bound");
  s.accel_forward_max_mps2 = p.get_positive("accel_forward_max_mps2");

  s.brake_kp_per_s = nonnegative(p, "brake_kp_per_s");
  s.brake_kd = nonnegative(p, "brake_kd");
  s.warning_interval_s = nonnegative(p, "warning_interval_s");
  s.max_snapshot_age_s = p.get_in_range("max_snapshot_age_s", 1e-3, 1e6);
  s.max_state_age_s = p.get_in_range("max_state_age_s", 1e-3, 1e6);

  s.yaw_command_max_lead_rad = p.get_in_range("yaw_command_max_lead_rad", 0.0, 3.0);
  s.detour_enabled = p.get_bool("detour_enabled");
  s.detour_lookahead_s = nonnegative(p, "detour_lookahead_s");
  s.detour_min_lookahead_m = p.get_positive("detour_min_lookahead_m");
  s.detour_clearance_m = nonnegative(p, "detour_clearance_m");
  s.detour_step_rad = p.get_positive("detour_step_rad");
  s.detour_max_rad = p.get_in_range("detour_max_rad", 0.0, 3.1);
  s.detour_switch_penalty_rad = nonnegative(p, "detour_switch_penalty_rad");
  s.detour_sample_m = p.get_positive("detour_sample_m");
  s.detour_pitch_step_rad = p.get_positive("detour_pitch_step_rad");
  s.detour_pitch_max_rad = p.get_in_range("detour_pitch_max_rad", 0.0, 1.4);
  s.detour_pitch_blocked_steps =
      static_cast<int>(p.get_in_range("detour_pitch_blocked_steps", 1, 1000));
  s.drag_compensation_per_s = nonnegative_vec3(p, "drag_compensation_per_s");

  s.ipopt.max_iter = static_cast<int>(p.get_in_range("ipopt.max_iter", 1, 10000));
  s.ipopt.tol = p.get_positive("ipopt.tol");
  s.ipopt.acceptable_tol = p.get_positive("ipopt.acceptable_tol");
  s.ipopt.linear_solver = p.get_string("ipopt.linear_solver");
  if (s.ipopt.linear_solver != "ma27" && s.ipopt.linear_solver != "mumps")
    p.fail("ipopt.linear_solver",
           "must be 'ma27' or 'mumps' (got '" + s.ipopt.linear_solver + "')");
  s.ipopt.mu_strategy = p.get_string("ipopt.mu_strategy");
  if (s.ipopt.mu_strategy != "monotone" && s.ipopt.mu_strategy != "adaptive")
    p.fail("ipopt.mu_strategy",
           "must be 'monotone' or 'adaptive' (got '" + s.ipopt.mu_strategy + "')");
  s.ipopt.mu_init = p.get_positive("ipopt.mu_init");
  s.ipopt.warm_start = p.get_bool("ipopt.warm_start");
  s.ipopt.warm_start_duals = p.get_bool("ipopt.warm_start_duals");
  s.ipopt.warm_start_bound_push = p.get_positive("ipopt.warm_start_bound_push");
  s.ipopt.warm_start_mult_bound_push = p.get_positive("ipopt.warm_start_mult_bound_push");
  s.ipopt.mumps_mem_percent = static_cast<int>(p.get_in_range("ipopt.mumps_mem_percent", 0, 10000));
  s.ipopt.mumps_pivot_order = static_cast<int>(p.get_in_range("ipopt.mumps_pivot_order", 0, 7));
  s.ipopt.mumps_scaling = static_cast<int>(p.get_in_range("ipopt.mumps_scaling", -2, 77));
  s.ipopt.print_level = static_cast<int>(p.get_in_range("ipopt.print_level", 0, 12));
  s.ipopt.reoptimize = p.get_bool("ipopt.reoptimize");
  s.ipopt.same_structure = p.get_bool("ipopt.same_structure");
  s.ipopt.cpu_timers = p.get_bool("ipopt.cpu_timers");
  s.ipopt.mumps_permuting_scaling =
      static_cast<int>(p.get_in_range("ipopt.mumps_permuting_scaling", 0, 7));
  s.ipopt.min_refinement_steps =
      static_cast<int>(p.get_in_range("ipopt.min_refinement_steps", 0, 100));
  s.ipopt.max_refinement_steps =
      static_cast<int>(p.get_in_range("ipopt.max_refinement_steps", 0, 100));

  s.model = models::load_point_mass_params();
  s.model.tau_inv_yaw_per_s = p.get_positive("yaw_tau_inv_per_s");
  return s;
}

}  // namespace kestrel::mpc
