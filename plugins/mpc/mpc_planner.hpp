#pragma once
// One MPC control step (paper section V), independent of the plugin plumbing:
//   1. N waypoints from the current position toward the goal at the desired speed;
//   2. waypoints closer than radius + d_s to an obstacle -> their nearest edge point
//      (all of them, not only the first as the public reference does; switchable);
//   3. the M nearest obstacle points of every waypoint;
//   4. solve the condensed NLP with Ipopt (warm-started, primal and dual);
//   5. re-query the M nearest points on the predicted trajectory and re-solve while they
//      change (at most max_rounds solves);
//   6. accept the first input, or brake when the solver failed or the plan still passes
//      closer than radius + d_s to an obstacle point (a failing later round falls back
//      to the previous round's plan, which is checked the same way).
// Two additions that are not in the paper (docs/mpc.md):
//   - detour heading: when the corridor toward the goal is blocked, step 1 lays the
//     waypoints along the nearest free heading, keeping the side of the last detour; when
//     no horizontal heading is free, along the smallest free climb or descent (3-D);
//   - drag feed-forward: the plant's rotor drag estimate is added to the sent command and
//     taken out of the measured thrust before planning (the NLP's model has no drag).
//
// Obstacles come through the ObstacleSource interface, so the planner runs on the
// perception's ObstacleMap (plugin) or on plain point lists (tests, benchmarks).
//
// One IpoptApplication is created in the constructor and reused for every solve
// (ReOptimizeTNLP after the first). plan() allocates nothing of its own; Ipopt still
// allocates its iterate vectors and the KKT solver's workspace per solve (docs/mpc.md).
#include <IpIpoptApplication.hpp>

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "models/point_mass/point_mass.hpp"
#include "plugins/messages/messages.hpp"
#include "plugins/mpc/condensed_nlp.hpp"
#include "plugins/mpc/mpc_settings.hpp"

namespace kestrel::mpc {

class ObstacleSource {
 public:
  virtual ~ObstacleSource() = default;
  // Up to m nearest obstacle points to p, nearest first; returns how many.
  virtual int nearest_obstacles(const Eigen::Vector3d& p, int m, Eigen::Vector3d* points,
                                double* distances_m) const = 0;
  virtual bool nearest_edge(const Eigen::Vector3d& p, Eigen::Vector3d* edge_point) const = 0;
  virtual double nearest_distance(const Eigen::Vector3d& p) const = 0;
  // nearest_distance(p) when that is < limit_m, otherwise any value >= limit_m: for the
  // "nearer than limit_m?" tests (corridor, edge adjustment), where a search capped at the
  // limit is much cheaper. Default: the unbounded query (exact everywhere).
  virtual double nearest_distance_within(const Eigen::Vector3d& p, double limit_m) const {
    (void)limit_m;
    return nearest_distance(p);
  }
};

// Brute-force source over point lists (tests and benchmarks; O(points) per query).
class PointListSource final : public ObstacleSource {
 public:
  PointListSource() = default;
  PointListSource(std::vector<Eigen::Vector3d> obstacles, std::vector<Eigen::Vector3d> edges)
      : obstacles_(std::move(obstacles)), edges_(std::move(edges)) {}
  int nearest_obstacles(const Eigen::Vector3d& p, int m, Eigen::Vector3d* points,
                        double* distances_m) const override;
  bool nearest_edge(const Eigen::Vector3d& p, Eigen::Vector3d* edge_point) const override;
  double nearest_distance(const Eigen::Vector3d& p) const override;
  const std::vector<Eigen::Vector3d>& obstacles() const { return obstacles_; }

 private:
  std::vector<Eigen::Vector3d> obstacles_;
  std::vector<Eigen::Vector3d> edges_;
};

struct PlanResult {
  msg::MpcFallback fallback = msg::MpcFallback::kNone;
  models::Input command = models::Input::Zero();  // a_cmd (3, incl. gravity), yaw_cmd wrapped
  int iterations = 0;                             // Ipopt iterations summed over the rounds
  int rounds = 0;                                 // solves this step
  int solver_status = 0;                          // Ipopt ApplicationReturnStatus of the last solve
  double clearance_m = 0;  // min distance of predicted positions 1..N to obstacle points
  double solve_s = 0;      // wall time of the Ipopt calls
  int steps = 0;           // N
  std::array<models::State, kMaxStages + 1> states{};  // predicted x_0..x_N
};

// Faults injected into the following plan() calls (the executive's fault mechanism, via
// the plugin's `solve_fail` and `nonfinite_solution` faults; tests set them directly).
struct PlanFaults {
  int fail_round = 0;               // 1-based round whose solve fails; -1 = every round; 0 none
  bool nonfinite_solution = false;  // the accepted solution gets a NaN, as if Ipopt gave one
};

class MpcPlanner {
 public:
  // Creates the Ipopt application and the NLP; throws ConfigError on bad settings.
  explicit MpcPlanner(const MpcSettings& settings);

  // One control step from state x0 toward `goal` at `speed_mps`.
  void plan(const models::State& x0, const Eigen::Vector3d& goal, double speed_mps,
            const ObstacleSource& obstacles, PlanResult& out);

  // The reference brake: a = -kp v - kd (a - g e_z) + g e_z, clamped; yaw command x's yaw.
  models::Input brake(const models::State& x) const;
  // The brake a fallback sends: brake(x) with the yaw command held at the yaw of the first of
  // consecutive brake steps (plan() and this; a plan accepted ends the hold). Sending the
  // measured yaw step after step is no hold: under a tilt across the heading the plant's
  // measured yaw (the heading of body x) and the commanded one (the vertical plane body x
  // lies in) differ, so the fed-back yaw ratchets until the brake is a pure roll: the camera
  // turns 90 deg away from what the vehicle brakes for, and the keyframes behind its new
  // body-x plane are dropped (docs/mpc.md "Fallback").
  models::Input fallback_brake(const models::State& x);
  // Clamps an acceleration command to the bounds (the disc in xy, [min, max] in z).
  Eigen::Vector3d clamp_accel(const Eigen::Vector3d& a) const;
  // A plan's acceleration with its component along x's heading cut to
  // accel_forward_max_mps2 while x moves forward (velocity along the heading >= 0): the
  // body-fixed camera keeps the level view ahead. Lateral, vertical and braking components
  // (toward a velocity along the heading that is negative) are kept.
  Eigen::Vector3d limit_forward_accel(const Eigen::Vector3d& a, const models::State& x) const;

  // In effect for every plan() until changed.
  void set_faults(const PlanFaults& faults) { faults_ = faults; }

  // Forget the previous solution: the next plan() starts cold (from hover).
  void reset_warm_start() { have_previous_ = false; }

  // The rotor drag acceleration R D R^T v the plant loses at state x (world axes), D the
  // body-frame drag_compensation_per_s, the body z axis along the measured thrust and the
  // body x axis toward the state's yaw. Zero when the compensation is off.
  Eigen::Vector3d drag_feedforward(const models::State& x) const;

  // Detour heading (step 1): the deviation (rad, + = left/counter-clockwise) from the
  // horizontal goal direction `dir` the waypoints take from p0, 0 when the corridor toward
  // the goal is free. Updates the remembered side. Used by plan(); public for tests.
  double choose_detour(const Eigen::Vector3d& p0, const Eigen::Vector3d& dir, double speed_mps,
                       double goal_distance_m, const ObstacleSource& obstacles);
  // The side of the last detour: +1 left, -1 right, 0 none yet.
  int detour_side() const { return detour_side_; }
  double detour_offset_rad() const { return detour_offset_rad_; }
  // The 3-D detour's climb (rad, + = up) of the last choice, 0 for a horizontal one. Set by
  // choose_detour() after detour_pitch_blocked_steps steps in a row without a free
  // horizontal heading, when a climb or descent is free; held while nothing is free.
  double detour_pitch_rad() const { return detour_pitch_rad_; }
  // Heights (m) the 3-D detour's corridors must end within (the plugin sets the escape's
  // altitude limits, cut to the scene's ceiling).
  void set_altitude_limits(double z_min_m, double z_max_m) {
    altitude_min_m_ = z_min_m;
    altitude_max_m_ = z_max_m;
  }
  // True when every test point p0 + s d (s = sample, 2 sample, .., length) is at least
  // `clearance_m` from the obstacle points. Tests first the s at which the last blocked
  // corridor was blocked (the neighbouring heading is usually blocked by the same trunk):
  // the same answer, sooner.
  bool corridor_free(const Eigen::Vector3d& p0, const Eigen::Vector3d& d, double length_m,
                     double clearance_m, const ObstacleSource& obstacles);

  // Low level, for tests and benchmarks: solve the NLP's current problem once, from
  // nlp().start() (warm: with its duals). Returns the Ipopt status; *iterations set.
  int solve_current(bool warm, int* iterations);

  CondensedMpcNlp& nlp() { return *nlp_; }
  const MpcSettings& settings() const { return settings_; }
  // Switches that may change between steps (ablations in benchmarks).
  void set_nearest_count(int m);
  void set_edge_adjustment(bool on) { settings_.edge_adjustment = on; }
  // The stuck escape flies its own targets with the detour heading off.
  void set_detour(bool on) { settings_.detour_enabled = on; }
  // The reference yaw looks at `point` instead of along the path while set (the escape:
  // backing off and sidestepping with the camera on the obstacle, so the keyframes keep
  // it); the waypoints are unchanged.
  void set_look_at(const Eigen::Vector3d& point) {
    look_at_ = point;
    look_at_set_ = true;
  }
  void clear_look_at() { look_at_set_ = false; }
  // The repulsion radius r_q (m) of the following plans; < 0: repulsion_radius_m. The stuck
  // escape flies its ways (corridors keeping escape_clearance_m) with a smaller one.
  void set_repulsion_radius(double r_m) { repulsion_radius_m_ = r_m; }

 private:
  void build_references(const models::State& x0, const Eigen::Vector3d& goal, double speed_mps,
                        const ObstacleSource& obstacles);
  // Queries the M nearest points of every stage at `positions` (k = 1..N); returns
  // true when any stage's set differs from the problem's current one.
  bool query_stages(const ObstacleSource& obstacles, const Eigen::Vector3d* positions);
  void prepare_start();
  // The 3-D detour's search: the cheapest (|pitch| + |heading offset| < max_cost_rad) climb
  // or descent whose corridor is free and ends within the altitude limits. False: none.
  bool choose_climb(const Eigen::Vector3d& p0, const Eigen::Vector3d& dir, double length_m,
                    double clearance_m, double max_cost_rad, const ObstacleSource& obstacles,
                    double* offset_rad, double* pitch_rad);

  MpcSettings settings_;
  Ipopt::SmartPtr<CondensedMpcNlp> nlp_;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app_;
  bool solved_once_ = false;
  bool max_iter_lowered_ = false;  // a re-solve ran with the rest of step_iterations_max
  PlanFaults faults_;
  bool have_previous_ = false;
  bool braking_ = false;  // the last step's command was fallback_brake()'s
  double brake_yaw_rad_ = 0;
  int detour_side_ = 0;
  double detour_offset_rad_ = 0;
  double detour_pitch_rad_ = 0;
  int blocked_steps_ = 0;  // consecutive steps without a free horizontal heading
  Eigen::Vector3d look_at_ = Eigen::Vector3d::Zero();
  bool look_at_set_ = false;
  int look_turn_side_ = 0;  // sign of the last turn toward look_at_ (0: none)
  static constexpr double kHalfTurnHysteresisRad = 2.79;  // 160 deg
  double repulsion_radius_m_ = -1;                        // < 0: settings_.repulsion_radius_m
  double altitude_min_m_ = 0.6, altitude_max_m_ = 5.5;    // mpc.yaml's escape_altitude_*
  double corridor_blocked_at_m_ = -1;  // s of the last blocked corridor test; -1: none
  NlpIterate previous_;
  std::array<Eigen::Vector3d, kMaxStages + 1> positions_{};
  std::array<double, kMaxNearest> dist_scratch_{};
  StageObstacles scratch_{};
};

// How many times Ipopt called our Ipopt::CpuTime / Ipopt::SysTime in this process (they
// replace libipopt's by symbol interposition, mpc_planner.cpp; ipopt.cpu_timers). 0 after a
// solve means the interposition no longer takes effect: the library times itself with
// getrusage and ipopt.cpu_timers false saves nothing.
std::uint64_t ipopt_interposed_timer_calls();

}  // namespace kestrel::mpc
