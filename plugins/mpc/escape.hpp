#pragma once
// The stuck state and its escape (docs/mpc.md "Stuck state and escape"; not in the paper).
//
// A mapless planner can hover in front of a wall or slide along it for ever. This watches
// the goal distance; when it has not dropped by escape_progress_min_m for
// escape_stuck_window_s (braking, hovering or sliding), it takes over the MPC's target:
//   1. back off: fly back along the path already flown (breadcrumbs every 0.5 m; flown
//      space is known free) to where the best goal distance was reached, then
//      escape_backoff_m further;
//   2. attempt: the best way not yet tried, in three dimensions: a sidestep (lateral, up
//      to escape_lateral_max_m every escape_lateral_step_m) and a height change (climb up
//      to escape_climb_m, descend to escape_altitude_min_m, every escape_height_step_m,
//      below the ceiling) to an approach point A, then escape_attempt_m straight along
//      the goal direction to B. It is free when p -> A and A -> B keep escape_clearance_m
//      (narrower than the detour's 0.8 m, so a 1.6 m window or a gap between branches
//      counts) from the obstacle map; cheapest first (|sidestep| + |height change|);
//      tried ways (their B) are remembered and skipped. The MPC flies to A at
//      escape_speed_mps, then to B at escape_run_speed_mps (given the path at those speeds
//      plus escape_attempt_timeout_s). While it backs
//      off, a way within escape_backoff_way_max_m of sidestep + height change seen free is
//      taken at once (from escape_backoff_way_after_m on): a back-off that retraces a slide along a
//      wall passes the window the slide passed (the detour's 0.8 m clearance rejects a 1.6 m
//      window); The back-off's target runs escape_backoff_lookahead_m along the flown path ahead of
//      the vehicle (never the chord: behind the camera the map is empty). A sideways
//      approach leg is flown looking along it, once the camera has turned (observe_yaw());
//      a leg seen blocked on the way ends the attempt at once (the next way from there, its
//      blocking point remembered). The MPC flies an attempt with r_q escape_repulsion_radius_m;
//   3. B reached: normal flight again with a fresh window; not reached in time: the next
//      attempt at once (back off first, escape_backoff_growth times further each time, so a
//      pocket deeper than the first back-off is left). Progress at any time ends the
//      escape, and a fresh escape (after new progress) starts with a fresh attempt count.
// The straight run of an attempt reaches escape_attempt_m past the best goal distance
// (not only past the point it starts from), so a way back into a known dead end is not
// "free". After escape_max_attempts attempts, when no untried candidate is free, after
// escape_max_time_s since the stuck detection, or escape_give_up_margin_s before the
// flight's time limit (set_time_limit()), the outcome is "no passage found": the MPC
// brakes and the run ends (exit 1), before the flight would time out. So does a flight
// that escaped at least once and is not at the goal by then. The target is flown by the
// ordinary MPC (its collision terms, its fallbacks), at the phase's speed, detour off.
//
// Nothing changes while the vehicle makes progress: flights that never get stuck are the
// same to the byte. update() allocates nothing (fixed arrays), takes no locks, no I/O.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>

#include "executive/base/params.hpp"
#include "plugins/messages/messages.hpp"
#include "plugins/mpc/mpc_planner.hpp"

namespace kestrel::mpc {

struct EscapeSettings {
  bool enabled = true;
  double stuck_window_s = 3.0;
  double progress_min_m = 1.0;
  double backoff_m = 4.0;
  double backoff_timeout_s = 3.0;
  double attempt_m = 5.0;
  double attempt_timeout_s = 2.0;
  double speed_mps = 2.0;          // approach legs (sidesteps, height changes)
  double backoff_speed_mps = 3.0;  // back along the flown path
  double run_speed_mps = 4.0;      // the straight run of an attempt, seen free
  int max_attempts = 5;
  double clearance_m = 0.45;
  double lateral_max_m = 8.0;
  double lateral_step_m = 0.4;
  double height_step_m = 0.5;
  double climb_m = 3.0;
  double altitude_min_m = 0.6;
  double altitude_max_m = 5.5;
  double tried_radius_m = 1.5;
  double sample_m = 0.2;
  double backoff_growth = 2.0;    // each further attempt backs off this many times further
  double max_time_s = 24.0;       // from the stuck detection to "no passage" at the latest
  double give_up_margin_s = 1.0;  // "no passage" this long before the flight's time limit
  // An approach leg longer than look_along_min_m whose horizontal direction is more than
  // look_along_rad off the goal direction is flown with the camera along it.
  double look_along_rad = 0.6;
  double look_along_min_m = 1.0;
  // The MPC's repulsion radius r_q while an attempt is flown (m).
  double repulsion_radius_m = 0.45;
  // Backing off, the target runs this far ahead of the vehicle along the flown path (m).
  double backoff_lookahead_m = 1.5;
  // On the straight run, the next attempt_m seen closer than this to a point: the attempt ends.
  double run_blocked_m = 0.1;
  // Backing off, a way whose |sidestep| + |height change| is at most this and that is seen
  // free is taken at once (m; 0: only at the back-off's end), once the vehicle is
  // backoff_way_after_m from where the back-off began.
  double backoff_way_max_m = 1.5;
  double backoff_way_after_m = 2.0;
};

// Parses the escape_* keys of the MPC's parameters (plugins/mpc/mpc.yaml). Throws
// ConfigError naming the key.
EscapeSettings load_escape_settings(const Params& p);

using EscapePhase = msg::MpcEscape;
const char* to_string(EscapePhase p);

class StuckEscape {
 public:
  static constexpr int kMaxBreadcrumbs = 512;
  static constexpr int kMaxTried = 64;

  static constexpr int kMaxCandidates = 1024;

  // Throws ConfigError when the candidate grid exceeds kMaxCandidates.
  explicit StuckEscape(const EscapeSettings& s);
  // The ceiling (m): the lower of escape_altitude_max_m and this (the scene bounds' top
  // minus a margin).
  void limit_ceiling(double z_max_m) { s_.altitude_max_m = std::min(s_.altitude_max_m, z_max_m); }
  // The flight ends (timeout) at t_s = limit_s: an escape still running at limit_s -
  // escape_give_up_margin_s ends in "no passage" instead. Default: no limit.
  void set_time_limit(double limit_s) { time_limit_s_ = limit_s; }

  // One step at time t_s at position p toward `goal`. Returns the phase; in kBackOff and
  // kAttempt, target() is where to fly instead of the goal. *started is set true on the
  // step a phase begins (the caller logs reason()).
  EscapePhase update(double t_s, const Eigen::Vector3d& p, const Eigen::Vector3d& goal,
                     const ObstacleSource& obstacles, bool* started);

  // The vehicle's yaw (rad), before update(): a sideways approach leg is flown only once the
  // camera looks along it. Not set (NaN): no wait.
  void observe_yaw(double yaw_rad) { yaw_rad_ = yaw_rad; }

  EscapePhase phase() const { return phase_; }
  const Eigen::Vector3d& target() const { return target_; }
  // The present attempt's approach point A (target() may hold where it began while the
  // camera turns to a sideways leg).
  const Eigen::Vector3d& approach() const { return approach_; }
  // Where the camera looks while the escape runs: the goal (the camera stays on what stopped
  // the vehicle), except on an approach leg that runs sideways to it (more than
  // escape_look_along_rad off, longer than escape_look_along_min_m): a point far along that
  // leg, so the leg is flown where the camera sees, not into a wall it never saw.
  Eigen::Vector3d look_at(const Eigen::Vector3d& goal) const {
    return phase_ == EscapePhase::kAttempt && !at_approach_ && look_along_ ? look_along_point_
                                                                           : goal;
  }
  // The speed limit of the present phase: escape_backoff_speed_mps backing off,
  // escape_speed_mps on an approach leg, escape_run_speed_mps on the straight run.
  double speed_mps() const;
  // Attempts of the present escape (reset by progress) and of the whole flight.
  int attempts() const { return attempts_; }
  int total_attempts() const { return total_attempts_; }
  // Why the current phase began (fixed buffer; stays valid until the next phase).
  const char* reason() const { return reason_.data(); }
  const EscapeSettings& settings() const { return s_; }

  // The candidate search, public for tests: the cheapest untried free way from p toward
  // goal (false: none); *approach = A, *through = B, *lateral_m (+ = left), *climb_m.
  // The straight run is escape_attempt_m long, or reaches escape_attempt_m past the goal
  // distance `best_goal_distance_m` when that is longer (never past the goal). Only ways
  // with |sidestep| + |height change| <= max_cost_m are considered.
  bool choose_way(const Eigen::Vector3d& p, const Eigen::Vector3d& goal,
                  const ObstacleSource& obstacles, Eigen::Vector3d* approach,
                  Eigen::Vector3d* through, double* lateral_m, double* climb_m,
                  double best_goal_distance_m = -1,
                  double max_cost_m = std::numeric_limits<double>::infinity());
  bool segment_free(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double clearance_m,
                    const ObstacleSource& obstacles) const;

 private:
  void drop_breadcrumb(const Eigen::Vector3d& p);
  // The i-th newest breadcrumb (1 = the newest).
  const Eigen::Vector3d& crumb(int i) const;
  // The breadcrumb (index as crumb(); 0: none, p itself) a back-off from p ends at, and the
  // length of the flown path to it (*path_m).
  int backoff_end(const Eigen::Vector3d& p, double beyond_best_m, double* path_m) const;
  // Moves the back-off's target along the flown path, escape_backoff_lookahead_m ahead of p.
  void advance_backoff(const Eigen::Vector3d& p);
  bool backoff_done(const Eigen::Vector3d& p) const;
  // escape_backoff_m x escape_backoff_growth ^ (back-offs so far in this escape).
  double backoff_distance_m() const;
  void start_backoff(double t_s, const Eigen::Vector3d& p);
  // Flies the way choose_way() put in target_ / through_ (the approach point, the run's end).
  void start_attempt(double t_s, const Eigen::Vector3d& p, const Eigen::Vector3d& goal,
                     double lateral_m, double climb_m);
  // Out of time (escape_max_time_s since the stuck detection, or the flight's limit).
  bool out_of_time(double t_s) const;
  bool tried(const Eigen::Vector3d& target) const;
  // An approach leg a -> b seen blocked: its nearest obstacle point is remembered, and no
  // later way passes closer to it than its clearance (the map forgets what the camera
  // turned away from).
  // The leg being flown (approach: to A; run: its next escape_attempt_m) is no longer free
  // in the map; *to = the end of the piece tested.
  bool leg_seen_blocked(const Eigen::Vector3d& p, const ObstacleSource& obstacles,
                        Eigen::Vector3d* to) const;
  void remember_blocking(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                         const ObstacleSource& obstacles);
  bool clear_of_remembered(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                           double clearance_m) const;
  // The clearance a way's first leg from p must keep: escape_clearance_m, or, next to an
  // obstacle already, a little less than the present distance.
  double leg_clearance(const Eigen::Vector3d& p, const ObstacleSource& obstacles) const;
  void resume(double t_s, double goal_distance_m);

  EscapeSettings s_;
  EscapePhase phase_ = EscapePhase::kNone;
  bool initialised_ = false;
  double best_goal_distance_m_ = 0;
  double best_t_s_ = 0;
  double phase_t_s_ = 0;
  double attempt_deadline_s_ = 0;  // the phase's timeout + its path at escape speed
  int attempts_ = 0;
  int total_attempts_ = 0;
  int backoffs_ = 0;        // back-offs of the present escape
  int backoff_end_ = 0;     // the back-off's last breadcrumb (crumb() index)
  int backoff_cursor_ = 0;  // the breadcrumb nearest the vehicle (crumb() index)
  double backoff_path_m_ = 0;
  Eigen::Vector3d backoff_start_ = Eigen::Vector3d::Zero();  // where the back-off began
  double stuck_t_s_ = -1;  // the present escape's stuck detection; -1: none
  double time_limit_s_ = 1e300;
  Eigen::Vector3d target_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d through_ = Eigen::Vector3d::Zero();
  bool at_approach_ = false;
  bool look_along_ = false;  // this attempt's approach leg is flown looking along it
  bool turned_ = false;      // ... and the camera has turned to it
  double leg_heading_rad_ = 0;
  double yaw_rad_ = std::numeric_limits<double>::quiet_NaN();
  Eigen::Vector3d approach_ = Eigen::Vector3d::Zero();  // A of the present attempt
  Eigen::Vector3d hold_ = Eigen::Vector3d::Zero();      // where it began
  Eigen::Vector3d look_along_point_ = Eigen::Vector3d::Zero();
  struct Candidate {
    double lateral_m, climb_m, cost;
  };
  std::array<Candidate, kMaxCandidates> candidates_{};
  int candidate_count_ = 0;
  std::array<Eigen::Vector3d, kMaxBreadcrumbs> crumbs_{};
  int crumb_count_ = 0;  // ring: the newest at (crumb_head_ - 1)
  int crumb_head_ = 0;
  std::int64_t crumbs_dropped_ = 0;  // all breadcrumbs ever dropped
  std::int64_t best_crumb_ = 0;      // crumbs_dropped_ when the best distance was reached
  std::array<Eigen::Vector3d, kMaxTried> blocking_{};  // ring of remembered blocking points
  int blocking_count_ = 0, blocking_head_ = 0;
  std::array<Eigen::Vector3d, kMaxTried> tried_{};
  int tried_count_ = 0;
  std::array<char, 200> reason_{};
};

}  // namespace kestrel::mpc
