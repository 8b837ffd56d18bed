#include "plugins/mpc/mpc_planner.hpp"

#include "plugins/mpc/dense_ma27.hpp"

#include <sys/resource.h>
#include <IpSolveStatistics.hpp>
#include <IpUtils.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "executive/base/error.hpp"

// ---- Ipopt's CPU timers ------------------------------------------------------------------
// Ipopt 3.11 times every phase of every iteration with Ipopt::CpuTime() and
// Ipopt::SysTime(), each a getrusage() system call: a measurable share of the MPC's time
// in bench_mpc (docs/mpc.md). 3.11 has no option to turn them off (3.14's timing_statistics), but
// libipopt calls both through its PLT, so these definitions in our program take their place
// (ELF symbol interposition). Their values feed only Ipopt's timing statistics and its
// max_cpu_time test (default 1e6 s; not set here), never a step of the algorithm. With
// ipopt.cpu_timers false (the default) they return 0; true: getrusage as the library does.
// Process-wide (one switch for every planner in the process; the last constructed sets it).
// Interposition works only as long as libipopt is a shared library whose calls go through
// its PLT: every call is counted (ipopt_interposed_timer_calls()), the MPC plugin reports
// the count in summary.json and a ctest checks it is > 0 in a flight of the `kestrel`
// program as linked (tests/cli/ipopt_timers.cmake).
namespace {
std::atomic<bool> ipopt_cpu_timers{true};
// A plain load + store, not an atomic increment (no locked instruction on Ipopt's hot
// path): concurrent planners may lose a count, never make it 0.
std::atomic<std::uint64_t> ipopt_timer_calls{0};
void count_timer_call() {
  ipopt_timer_calls.store(ipopt_timer_calls.load(std::memory_order_relaxed) + 1,
                          std::memory_order_relaxed);
}

double rusage_seconds(bool system) {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const timeval& t = system ? usage.ru_stime : usage.ru_utime;
  return static_cast<double>(t.tv_sec) + 1.0e-6 * static_cast<double>(t.tv_usec);
}
}  // namespace

namespace Ipopt {
Number CpuTime() {
  count_timer_call();
  return ipopt_cpu_timers.load(std::memory_order_relaxed) ? rusage_seconds(false) : 0.0;
}
Number SysTime() {
  count_timer_call();
  return ipopt_cpu_timers.load(std::memory_order_relaxed) ? rusage_seconds(true) : 0.0;
}
}  // namespace Ipopt

namespace kestrel::mpc {

std::uint64_t ipopt_interposed_timer_calls() {
  return ipopt_timer_calls.load(std::memory_order_relaxed);
}

using models::State;

namespace {
// d turned by angle about the world z axis (a heading change; d's vertical part kept).
Eigen::Vector3d turned_about_z(const Eigen::Vector3d& d, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return Eigen::Vector3d(c * d.x() - s * d.y(), s * d.x() + c * d.y(), d.z());
}
}  // namespace

// ---- PointListSource -------------------------------------------------------------------

int PointListSource::nearest_obstacles(const Eigen::Vector3d& p, int m, Eigen::Vector3d* points,
                                       double* distances_m) const {
  // Insertion into a sorted array of at most m (<= kMaxNearest) entries.
  int count = 0;
  for (const auto& o : obstacles_) {
    const double d = (o - p).norm();
    if (count == m && d >= distances_m[m - 1]) continue;
    int i = count < m ? count++ : m - 1;
    while (i > 0 && distances_m[i - 1] > d) {
      distances_m[i] = distances_m[i - 1];
      points[i] = points[i - 1];
      --i;
    }
    distances_m[i] = d;
    points[i] = o;
  }
  return count;
}

bool PointListSource::nearest_edge(const Eigen::Vector3d& p, Eigen::Vector3d* edge_point) const {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& e : edges_) {
    const double d = (e - p).squaredNorm();
    if (d < best) {
      best = d;
      *edge_point = e;
    }
  }
  return !edges_.empty();
}

double PointListSource::nearest_distance(const Eigen::Vector3d& p) const {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& o : obstacles_) best = std::min(best, (o - p).squaredNorm());
  return std::sqrt(best);
}

// ---- MpcPlanner ------------------------------------------------------------------------

MpcPlanner::MpcPlanner(const MpcSettings& settings) : settings_(settings) {
  nlp_ = new CondensedMpcNlp(settings_);
  app_ = IpoptApplicationFactory();
  const IpoptSettings& ip = settings_.ipopt;
  ipopt_cpu_timers.store(ip.cpu_timers, std::memory_order_relaxed);
  auto opt = app_->Options();
  opt->SetIntegerValue("print_level", ip.print_level);
  opt->SetStringValue("sb", "yes");  // no banner
  opt->SetIntegerValue("max_iter", ip.max_iter);
  opt->SetNumericValue("tol", ip.tol);
  opt->SetNumericValue("acceptable_tol", ip.acceptable_tol);
  opt->SetStringValue("mu_strategy", ip.mu_strategy);
  opt->SetStringValue("hessian_approximation", "exact");
  opt->SetStringValue("linear_solver", ip.linear_solver);
  if (ip.linear_solver == "ma27") {
    // The dense solver (plugins/mpc/dense_ma27.hpp) must already be loaded when Ipopt
    // dlopens "libhsl.so"; this reference keeps it linked. MA27's MC19 scaling is HSL's.
    if (kestrel_dense_ma27_workspace(1, 1) <= 0)
      throw ConfigError("mpc: the dense KKT solver (libhsl.so) is not usable");
    opt->SetStringValue("linear_system_scaling", "none");
    // Ipopt allocates 5x what MA27AD asks for, per solve (HSL's MA27 may need more during
    // the factorization); the dense solver needs exactly what it reports.
    opt->SetNumericValue("ma27_la_init_factor", 1.0);
    opt->SetNumericValue("ma27_liw_init_factor", 1.0);
  }
  opt->SetIntegerValue("mumps_mem_percent", ip.mumps_mem_percent);
  opt->SetIntegerValue("mumps_pivot_order", ip.mumps_pivot_order);
  opt->SetIntegerValue("mumps_scaling", ip.mumps_scaling);
  opt->SetIntegerValue("mumps_permuting_scaling", ip.mumps_permuting_scaling);
  opt->SetIntegerValue("min_refinement_steps", ip.min_refinement_steps);
  opt->SetIntegerValue("max_refinement_steps", ip.max_refinement_steps);
  opt->SetNumericValue("warm_start_bound_push", ip.warm_start_bound_push);
  opt->SetNumericValue("warm_start_mult_bound_push", ip.warm_start_mult_bound_push);
  if (app_->Initialize() != Ipopt::Solve_Succeeded)
    throw ConfigError("mpc: Ipopt initialisation failed (check the ipopt.* options)");
  previous_ = nlp_->result();
  scratch_ = StageObstacles{};
}

void MpcPlanner::set_nearest_count(int m) {
  settings_.nearest_count = std::clamp(m, 0, kMaxNearest);
}

Eigen::Vector3d MpcPlanner::clamp_accel(const Eigen::Vector3d& a) const {
  // The vehicle's bound is the disc |a_xy| <= max whatever the NLP used (box or disc).
  Eigen::Vector3d out = a;
  const double amax = settings_.accel_xy_max_mps2;
  const double n = out.head<2>().norm();
  if (n > amax) out.head<2>() *= amax / n;
  out(2) = std::clamp(out(2), settings_.accel_z_min_mps2, settings_.accel_z_max_mps2);
  return out;
}

Eigen::Vector3d MpcPlanner::limit_forward_accel(const Eigen::Vector3d& a, const State& x) const {
  const double yaw = x(models::kYaw);
  const Eigen::Vector2d heading(std::cos(yaw), std::sin(yaw));
  const double forward = a.head<2>().dot(heading),
               excess = forward - settings_.accel_forward_max_mps2;
  // At or above the xy bound the limit is off, also for the box's diagonal (up to sqrt(2) x
  // the bound before clamp_accel()): the reference's command, to the bit.
  if (settings_.accel_forward_max_mps2 >= settings_.accel_xy_max_mps2 || excess <= 0 ||
      x.segment<2>(models::kVx).dot(heading) < 0)
    return a;
  Eigen::Vector3d out = a;
  out.head<2>() -= excess * heading;
  return out;
}

models::Input MpcPlanner::brake(const State& x) const {
  const Eigen::Vector3d g(0, 0, settings_.model.gravity_mps2);
  const Eigen::Vector3d v = x.segment<3>(models::kVx);
  const Eigen::Vector3d a = x.segment<3>(models::kAx);
  const Eigen::Vector3d cmd =
      clamp_accel(-settings_.brake_kp_per_s * v - settings_.brake_kd * (a - g) + g);
  models::Input u;
  u << cmd, models::wrap_angle(x(models::kYaw));
  return u;
}

models::Input MpcPlanner::fallback_brake(const State& x) {
  models::Input u = brake(x);
  if (!braking_) brake_yaw_rad_ = u(3);
  braking_ = true;
  u(3) = brake_yaw_rad_;
  return u;
}

Eigen::Vector3d MpcPlanner::drag_feedforward(const State& x) const {
  const Eigen::Vector3d& d = settings_.drag_compensation_per_s;
  if (d.isZero()) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d a = x.segment<3>(models::kAx);
  const double thrust = a.norm();
  const Eigen::Vector3d z_b =
      thrust > 1e-6 ? Eigen::Vector3d(a / thrust) : Eigen::Vector3d::UnitZ();
  const double yaw = x(models::kYaw);
  Eigen::Vector3d y_b = z_b.cross(Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0));
  if (y_b.norm() < 1e-6) y_b = z_b.cross(Eigen::Vector3d::UnitX());  // thrust horizontal: any frame
  y_b.normalize();
  Eigen::Matrix3d r;
  r << y_b.cross(z_b), y_b, z_b;
  return r * d.asDiagonal() * r.transpose() * x.segment<3>(models::kVx);
}

bool MpcPlanner::corridor_free(const Eigen::Vector3d& p0, const Eigen::Vector3d& d, double length,
                               double clearance, const ObstacleSource& obstacles) {
  const double ds = settings_.detour_sample_m;
  // The remembered s is a value of the loop below (the same accumulation of ds), so a
  // blocked point there is one the loop would find too.
  const double hint = corridor_blocked_at_m_;
  if (hint > 0 && hint <= length + 1e-9 &&
      obstacles.nearest_distance_within(p0 + hint * d, clearance) < clearance)
    return false;
  for (double s = ds; s <= length + 1e-9; s += ds) {
    if (s == hint) continue;  // tested above
    if (obstacles.nearest_distance_within(p0 + s * d, clearance) < clearance) {
      corridor_blocked_at_m_ = s;
      return false;
    }
  }
  return true;
}

double MpcPlanner::choose_detour(const Eigen::Vector3d& p0, const Eigen::Vector3d& dir,
                                 double speed, double goal_distance,
                                 const ObstacleSource& obstacles) {
  const double length = std::min(goal_distance, std::max(settings_.detour_min_lookahead_m,
                                                         speed * settings_.detour_lookahead_s));
  // Next to an obstacle already (passing a trunk), a heading counts as free when it keeps
  // at least the present distance: otherwise every heading would be blocked at its start.
  // `here` matters only below detour_clearance_m + kHereSlack (above it the clearance is
  // detour_clearance_m), so the bounded query suffices; 1e-6 m more keeps the rounding of
  // here - kHereSlack on the right side of detour_clearance_m at that boundary.
  constexpr double kHereSlack = 0.05;
  const double here =
      obstacles.nearest_distance_within(p0, settings_.detour_clearance_m + kHereSlack + 1e-6);
  const double clearance = std::min(settings_.detour_clearance_m,
                                    std::max(settings_.collision_distance_m(), here - kHereSlack));
  if (corridor_free(p0, dir, length, clearance, obstacles)) {
    detour_offset_rad_ = 0;
    detour_pitch_rad_ = 0;
    blocked_steps_ = 0;
    return 0;  // the side is remembered for the next blockage
  }
  const int steps =
      static_cast<int>(std::floor(settings_.detour_max_rad / settings_.detour_step_rad + 1e-9));
  double left = -1, right = -1;  // smallest free deviation on each side, -1: none
  for (int k = 1; k <= steps && (left < 0 || right < 0); ++k) {
    const double off = k * settings_.detour_step_rad;
    if (left < 0 && corridor_free(p0, turned_about_z(dir, off), length, clearance, obstacles))
      left = off;
    if (right < 0 && corridor_free(p0, turned_about_z(dir, -off), length, clearance, obstacles))
      right = off;
  }
  const bool have_horizontal = left >= 0 || right >= 0;
  double choice = detour_offset_rad_;  // nothing free: hold the last choice
  if (have_horizontal) {
    const double penalty = settings_.detour_switch_penalty_rad;
    const double cost_left = left < 0 ? 1e9 : left + (detour_side_ == -1 ? penalty : 0.0);
    const double cost_right = right < 0 ? 1e9 : right + (detour_side_ == 1 ? penalty : 0.0);
    choice = cost_left <= cost_right ? left : -right;
  }
  // 3-D: after detour_pitch_blocked_steps steps in a row without a free horizontal heading
  // (a beam or a wall across the course, close ahead), the cheapest free climb or descent.
  // Not sooner: the camera sees little above and below, so a climbing corridor is often
  // "free" of what was seen, and a forest trunk is passed in the horizontal.
  blocked_steps_ = have_horizontal ? 0 : blocked_steps_ + 1;
  double offset = 0, pitch = 0;
  if (settings_.detour_pitch_max_rad > 0 &&
      blocked_steps_ >= settings_.detour_pitch_blocked_steps &&
      choose_climb(p0, dir, length, clearance, 1e9, obstacles, &offset, &pitch)) {
    detour_offset_rad_ = offset;
    detour_pitch_rad_ = pitch;
    if (offset != 0) detour_side_ = offset > 0 ? 1 : -1;
    return detour_offset_rad_;
  }
  if (!have_horizontal) {
    // Hold the last choice, its climb included while that stays within the altitude limits.
    const double end_z = p0.z() + length * std::sin(detour_pitch_rad_);
    if (end_z > altitude_max_m_ || end_z < altitude_min_m_) detour_pitch_rad_ = 0;
    return detour_offset_rad_;
  }
  detour_pitch_rad_ = 0;
  detour_side_ = choice > 0 ? 1 : -1;
  detour_offset_rad_ = choice;
  return detour_offset_rad_;
}

bool MpcPlanner::choose_climb(const Eigen::Vector3d& p0, const Eigen::Vector3d& dir, double length,
                              double clearance, double max_cost_rad,
                              const ObstacleSource& obstacles, double* offset, double* pitch) {
  Eigen::Vector3d horizontal(dir.x(), dir.y(), 0);
  if (horizontal.norm() < 1e-9) return false;
  horizontal.normalize();
  const double ps = settings_.detour_pitch_step_rad, ys = settings_.detour_step_rad;
  const int pitches = static_cast<int>(std::floor(settings_.detour_pitch_max_rad / ps + 1e-9));
  const int yaws = static_cast<int>(std::floor(settings_.detour_max_rad / ys + 1e-9));
  double best = max_cost_rad;  // cost |pitch| + |heading offset|, strictly below this
  bool found = false;
  for (int k = 1; k <= pitches; ++k)
    for (const double up : {1.0, -1.0}) {  // climbing first at equal cost (the ground is near)
      const double pt = up * k * ps;
      const double end_z = p0.z() + length * std::sin(pt);
      if (end_z > altitude_max_m_ || end_z < altitude_min_m_) continue;
      for (int j = 0; j <= yaws && k * ps + j * ys < best - 1e-9; ++j)
        for (const double side : {1.0, -1.0}) {
          if (j == 0 && side < 0) continue;
          const double off = side * j * ys;
          const Eigen::Vector3d d = std::cos(pt) * turned_about_z(horizontal, off) +
                                    std::sin(pt) * Eigen::Vector3d::UnitZ();
          if (!corridor_free(p0, d, length, clearance, obstacles)) continue;
          best = k * ps + j * ys;
          *offset = off;
          *pitch = pt;
          found = true;
          break;  // the other side costs the same: the first side found wins
        }
    }
  return found;
}

void MpcPlanner::build_references(const State& x0, const Eigen::Vector3d& goal, double speed,
                                  const ObstacleSource& obstacles) {
  MpcProblem& pr = nlp_->problem();
  const int n = nlp_->horizon();
  const Eigen::Vector3d p0 = x0.segment<3>(models::kPx);
  const double yaw0 = x0(models::kYaw);
  const Eigen::Vector3d to_goal = goal - p0;
  const double dist = to_goal.norm();
  const Eigen::Vector3d dir =
      dist > 1e-9 ? Eigen::Vector3d(to_goal / dist) : Eigen::Vector3d::Zero();
  // Heading of the waypoint frame and the reference yaw: the horizontal goal direction
  // (unwrapped to within pi of the current yaw, so no 2 pi jump), or the current yaw
  // when the goal is straight above/below or reached.
  const double horiz = to_goal.head<2>().norm();
  double heading = horiz > 1e-6 ? std::atan2(to_goal.y(), to_goal.x()) : yaw0;
  // Detour: the waypoints (and the frame and yaw reference) along a free heading instead.
  Eigen::Vector3d path = dir;
  double detour = 0;
  if (settings_.detour_enabled && horiz > 1e-6)
    detour = choose_detour(p0, dir, speed, dist, obstacles);
  if (detour != 0) {
    path = turned_about_z(dir, detour);
    heading += detour;
  }
  // 3-D detour: the same heading, climbing or descending (detour_pitch_rad_ != 0 only
  // while no horizontal heading is free).
  const double pitch = settings_.detour_enabled ? detour_pitch_rad_ : 0.0;
  if (pitch != 0) {
    Eigen::Vector3d h(path.x(), path.y(), 0);
    if (h.norm() > 1e-9)
      path = std::cos(pitch) * h.normalized() + std::sin(pitch) * Eigen::Vector3d::UnitZ();
  }
  const bool detouring = detour != 0 || pitch != 0;
  pr.x0 = x0;
  pr.repulsion_radius_m = repulsion_radius_m_;
  pr.heading_rad = heading;
  double look = heading;
  if (look_at_set_) {
    const Eigen::Vector3d to = look_at_ - p0;
    if (to.head<2>().norm() > 1e-6) look = std::atan2(to.y(), to.x());
  }
  double turn = models::wrap_angle(look - yaw0);
  if (look_at_set_) {
    // Looking at a point behind the vehicle (the escape turning to a leg on the other side),
    // the wrapped turn flips sign from one step to the next and the yaw command alternates
    // between turning left and right: no turn at all. Past 160 deg, keep the last side.
    if (std::abs(turn) > kHalfTurnHysteresisRad && look_turn_side_ != 0 &&
        (turn > 0) != (look_turn_side_ > 0))
      turn -= std::copysign(2 * M_PI, turn);
    look_turn_side_ = turn >= 0 ? 1 : -1;
  } else {
    look_turn_side_ = 0;
  }
  pr.yaw_ref_rad = yaw0 + turn;
  const double step = speed * settings_.dt_s;
  for (int k = 1; k <= n; ++k) {
    const double s = k * step;
    const bool reached = !detouring && s >= dist;
    pr.waypoint_position_m[k] = reached ? goal : Eigen::Vector3d(p0 + s * path);
    pr.waypoint_velocity_mps[k] = reached ? Eigen::Vector3d::Zero() : Eigen::Vector3d(speed * path);
    // A climbing or descending detour's horizon reaches beyond its tested corridor: its
    // waypoints stay within the altitude limits (level where they would leave them).
    if (pitch != 0) {
      Eigen::Vector3d& w = pr.waypoint_position_m[k];
      const double z =
          std::clamp(w.z(), std::min(altitude_min_m_, p0.z()), std::max(altitude_max_m_, p0.z()));
      if (z != w.z()) {
        w.z() = z;
        pr.waypoint_velocity_mps[k].z() = 0;
      }
    }
  }
  if (settings_.edge_adjustment) {
    const double unsafe = settings_.collision_distance_m();
    for (int k = 1; k <= n; ++k) {
      Eigen::Vector3d edge;
      if (obstacles.nearest_distance_within(pr.waypoint_position_m[k], unsafe) < unsafe &&
          obstacles.nearest_edge(pr.waypoint_position_m[k], &edge))
        pr.waypoint_position_m[k] = edge;
    }
  }
  // The terminal target is the last waypoint (paper V-B).
  pr.goal_position_m = pr.waypoint_position_m[n];
  pr.goal_velocity_mps = pr.waypoint_velocity_mps[n];
}

bool MpcPlanner::query_stages(const ObstacleSource& obstacles, const Eigen::Vector3d* positions) {
  MpcProblem& pr = nlp_->problem();
  const int m = settings_.nearest_count;
  const double rq = repulsion_radius_m_ >= 0 ? repulsion_radius_m_ : settings_.repulsion_radius_m;
  const double active_range = rq + 40.0 / settings_.collision_beta_per_m;
  bool changed = false;
  for (int k = 1; k <= nlp_->horizon(); ++k) {
    scratch_.count = m > 0 ? obstacles.nearest_obstacles(positions[k], m, scratch_.points.data(),
                                                         dist_scratch_.data())
                           : 0;
    StageObstacles& st = pr.obstacles[k];
    bool same = scratch_.count == st.count;
    for (int i = 0; same && i < st.count; ++i) same = scratch_.points[i] == st.points[i];
    if (same) continue;
    // A change matters when a new point is closer to the predicted position than every
    // old one by more than requery_tolerance_m, within the range where the collision term
    // is not dropped (r_q + 40 / beta). Other changes are taken silently.
    double new_nearest = std::numeric_limits<double>::infinity();
    double old_nearest = std::numeric_limits<double>::infinity();
    for (int i = 0; i < scratch_.count; ++i) new_nearest = std::min(new_nearest, dist_scratch_[i]);
    for (int i = 0; i < st.count; ++i)
      old_nearest = std::min(old_nearest, (st.points[i] - positions[k]).norm());
    if (new_nearest < active_range && new_nearest < old_nearest - settings_.requery_tolerance_m)
      changed = true;
    st = scratch_;
  }
  return changed;
}

void MpcPlanner::prepare_start() {
  NlpIterate& start = nlp_->start();
  if (have_previous_ && settings_.ipopt.warm_start) {
    // Shift by one stage: u_j <- u_{j+1}, the last repeated; same for the multipliers.
    // With input blocks the value for block b is the old block holding stage b*size + 1.
    const int nb = nlp_->blocks(), size = nlp_->block_size();
    for (int a = 0; a < 3; ++a)
      for (int j = 0; j < nb; ++j) {
        const int src = CondensedMpcNlp::var(a, std::min((j * size + 1) / size, nb - 1), nb);
        const int dst = CondensedMpcNlp::var(a, j, nb);
        start.u[dst] = previous_.u[src];
        start.z_lower[dst] = previous_.z_lower[src];
        start.z_upper[dst] = previous_.z_upper[src];
      }
    for (int j = 0; j < nlp_->num_constraints(); ++j)
      start.lambda[j] = previous_.lambda[std::min((j * size + 1) / size, nb - 1)];
    start.has_duals = true;
  } else {
    const double hover_z = settings_.model.gravity_mps2 / settings_.model.gain_a(2);
    const int nb = nlp_->blocks();
    for (int j = 0; j < nb; ++j) {
      start.u[CondensedMpcNlp::var(0, j, nb)] = 0;
      start.u[CondensedMpcNlp::var(1, j, nb)] = 0;
      start.u[CondensedMpcNlp::var(2, j, nb)] =
          std::clamp(hover_z, settings_.accel_z_min_mps2, settings_.accel_z_max_mps2);
    }
    start.has_duals = false;
  }
}

int MpcPlanner::solve_current(bool warm, int* iterations) {
  auto opt = app_->Options();
  const bool use_duals = warm && nlp_->start().has_duals && settings_.ipopt.warm_start_duals;
  opt->SetStringValue("warm_start_init_point", use_duals ? "yes" : "no");
  opt->SetNumericValue("mu_init", use_duals ? settings_.ipopt.mu_init : 0.1);
  Ipopt::ApplicationReturnStatus status;
  // With bounds only Ipopt expects a positive definite KKT matrix: the dense solver then
  // skips counting the negative eigenvalues of one that is not (dense_ma27.hpp).
  const DenseMa27DefinitenessOnly definiteness_only(nlp_->num_constraints() == 0);
  if (solved_once_ && settings_.ipopt.reoptimize) {
    status = app_->ReOptimizeTNLP(nlp_);
  } else {
    status = app_->OptimizeTNLP(nlp_);
    solved_once_ = true;
    // From now on every solve has this one's structure: keep the linear solver's analysis.
    if (settings_.ipopt.reoptimize && settings_.ipopt.same_structure)
      opt->SetStringValue("warm_start_same_structure", "yes");
  }
  int iters = 0;
  auto stats = app_->Statistics();
  if (Ipopt::IsValid(stats)) iters = stats->IterationCount();
  if (iterations) *iterations = iters;
  return static_cast<int>(status);
}

static bool usable(int status) {
  switch (static_cast<Ipopt::ApplicationReturnStatus>(status)) {
    case Ipopt::Solve_Succeeded:
    case Ipopt::Solved_To_Acceptable_Level:
    case Ipopt::Maximum_Iterations_Exceeded:
    case Ipopt::Search_Direction_Becomes_Too_Small:
    case Ipopt::Feasible_Point_Found: return true;
    default: return false;
  }
}

void MpcPlanner::plan(const State& x0, const Eigen::Vector3d& goal, double speed,
                      const ObstacleSource& obstacles, PlanResult& out) {
  const int n = nlp_->horizon();
  out.steps = n;
  out.iterations = 0;
  out.rounds = 0;
  out.solve_s = 0;
  out.fallback = msg::MpcFallback::kNone;
  out.clearance_m = std::numeric_limits<double>::infinity();

  // Plan for the drag-free model: the thrust the plant loses to drag is not the plan's.
  const Eigen::Vector3d drag = drag_feedforward(x0);
  State xp = x0;
  xp.segment<3>(models::kAx) -= drag;
  build_references(xp, goal, speed, obstacles);
  query_stages(obstacles, nlp_->problem().waypoint_position_m.data());
  nlp_->problem_changed(true);
  prepare_start();

  bool warm = have_previous_ && settings_.ipopt.warm_start;
  int status = 0;
  // The accepted iterate: this round's result, or, when a later round fails, the previous
  // round's (kept in the start iterate), whose prediction is still in out.states.
  NlpIterate* accepted = nullptr;
  for (int round = 0; round < settings_.max_rounds; ++round) {
    nlp_->set_inject_failure(faults_.fail_round == -1 || faults_.fail_round == round + 1);
    int iters = 0;
    const auto t0 = std::chrono::steady_clock::now();
    status = solve_current(warm, &iters);
    out.solve_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    out.iterations += iters;
    out.rounds = round + 1;
    if (!usable(status)) {
      if (round > 0) accepted = &nlp_->start();
      break;
    }
    accepted = &nlp_->mutable_result();
    nlp_->predict(nlp_->result().u.data(), out.states.data());
    if (round + 1 == settings_.max_rounds) break;
    // The step's iteration budget spent: this round's plan (checked below like any other).
    const int budget = settings_.step_iterations_max;
    if (budget > 0 && out.iterations >= budget) break;
    for (int k = 0; k <= n; ++k) positions_[k] = out.states[k].segment<3>(models::kPx);
    if (!query_stages(obstacles, positions_.data())) break;
    if (budget > 0) {
      app_->Options()->SetIntegerValue("max_iter",
                                       std::min(settings_.ipopt.max_iter, budget - out.iterations));
      max_iter_lowered_ = true;
    }
    nlp_->problem_changed(false);
    // Next round starts from this round's solution, primal and dual.
    NlpIterate& start = nlp_->start();
    const NlpIterate& res = nlp_->result();
    std::copy(res.u.begin(), res.u.end(), start.u.begin());
    std::copy(res.z_lower.begin(), res.z_lower.end(), start.z_lower.begin());
    std::copy(res.z_upper.begin(), res.z_upper.end(), start.z_upper.begin());
    std::copy(res.lambda.begin(), res.lambda.end(), start.lambda.begin());
    start.has_duals = true;
    warm = settings_.ipopt.warm_start;
  }
  out.solver_status = status;
  if (max_iter_lowered_) {
    app_->Options()->SetIntegerValue("max_iter", settings_.ipopt.max_iter);
    max_iter_lowered_ = false;
  }
  nlp_->set_inject_failure(false);
  if (faults_.nonfinite_solution && accepted != nullptr)
    accepted->u[0] = std::numeric_limits<double>::quiet_NaN();

  bool ok = accepted != nullptr;
  if (ok) {
    const auto& u = accepted->u;
    for (int i = 0; i < nlp_->num_variables(); ++i) ok = ok && std::isfinite(u[i]);
  }
  if (!ok) {
    out.fallback = msg::MpcFallback::kSolverFailed;
  } else {
    // The minimum over the stages, exact: a stage changes it only when nearer than the
    // running minimum, so each query is bounded by it (the first one is not: +inf).
    for (int k = 1; k <= n; ++k)
      out.clearance_m =
          std::min(out.clearance_m, obstacles.nearest_distance_within(
                                        out.states[k].segment<3>(models::kPx), out.clearance_m));
    if (out.clearance_m < settings_.collision_distance_m())
      out.fallback = msg::MpcFallback::kStillColliding;
  }

  if (out.fallback != msg::MpcFallback::kNone) {
    out.command = fallback_brake(x0);
    have_previous_ = false;
    if (out.fallback == msg::MpcFallback::kSolverFailed) {
      // Show the brake's own course as the "plan" (the model under the brake command).
      out.states[0] = x0;
      for (int k = 0; k < n; ++k)
        out.states[k + 1] = models::rk4_step(out.states[k], out.command, settings_.dt_s,
                                             settings_.rk4_substeps, settings_.model);
    }
    return;
  }
  const auto& u = accepted->u;
  const int nb = nlp_->blocks();
  const Eigen::Vector3d a(u[CondensedMpcNlp::var(0, 0, nb)], u[CondensedMpcNlp::var(1, 0, nb)],
                          u[CondensedMpcNlp::var(2, 0, nb)]);
  // Unwrapped around the yaw reference (within pi of x0's yaw): the lead is a real turn.
  const double yaw0 = x0(models::kYaw), max_lead = settings_.yaw_command_max_lead_rad;
  const double lead = std::clamp(nlp_->yaw_commands()[0] - yaw0, -max_lead, max_lead);
  out.command << clamp_accel(limit_forward_accel(a, x0) + drag), models::wrap_angle(yaw0 + lead);
  braking_ = false;
  std::copy(u.begin(), u.end(), previous_.u.begin());
  const NlpIterate& res = *accepted;
  std::copy(res.z_lower.begin(), res.z_lower.end(), previous_.z_lower.begin());
  std::copy(res.z_upper.begin(), res.z_upper.end(), previous_.z_upper.begin());
  std::copy(res.lambda.begin(), res.lambda.end(), previous_.lambda.begin());
  have_previous_ = true;
}

}  // namespace kestrel::mpc
