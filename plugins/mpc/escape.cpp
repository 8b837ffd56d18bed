#include "plugins/mpc/escape.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "executive/base/error.hpp"

namespace kestrel::mpc {

EscapeSettings load_escape_settings(const Params& p) {
  EscapeSettings s;
  s.enabled = p.get_bool("escape_enabled");
  s.stuck_window_s = p.get_positive("escape_stuck_window_s");
  s.progress_min_m = p.get_positive("escape_progress_min_m");
  s.backoff_m = p.get_in_range("escape_backoff_m", 0.0, 100.0);
  s.backoff_timeout_s = p.get_positive("escape_backoff_timeout_s");
  s.attempt_m = p.get_positive("escape_attempt_m");
  s.attempt_timeout_s = p.get_positive("escape_attempt_timeout_s");
  s.speed_mps = p.get_positive("escape_speed_mps");
  s.backoff_speed_mps = p.get_positive("escape_backoff_speed_mps");
  s.run_speed_mps = p.get_positive("escape_run_speed_mps");
  s.max_attempts =
      static_cast<int>(p.get_in_range("escape_max_attempts", 0, StuckEscape::kMaxTried));
  s.clearance_m = p.get_positive("escape_clearance_m");
  s.lateral_max_m = p.get_in_range("escape_lateral_max_m", 0.0, 100.0);
  s.lateral_step_m = p.get_positive("escape_lateral_step_m");
  s.height_step_m = p.get_positive("escape_height_step_m");
  s.climb_m = p.get_in_range("escape_climb_m", 0.0, 100.0);
  s.altitude_min_m = p.get_double("escape_altitude_min_m");
  s.altitude_max_m = p.get_double("escape_altitude_max_m");
  if (!(s.altitude_max_m > s.altitude_min_m))
    p.fail("escape_altitude_max_m",
           "must be > escape_altitude_min_m (got " + std::to_string(s.altitude_max_m) + ")");
  s.tried_radius_m = p.get_positive("escape_tried_radius_m");
  s.sample_m = p.get_positive("escape_sample_m");
  s.backoff_growth = p.get_in_range("escape_backoff_growth", 1.0, 10.0);
  s.max_time_s = p.get_positive("escape_max_time_s");
  s.give_up_margin_s = p.get_in_range("escape_give_up_margin_s", 0.0, 1e6);
  s.look_along_rad = p.get_in_range("escape_look_along_rad", 0.0, M_PI);
  s.look_along_min_m = p.get_in_range("escape_look_along_min_m", 0.0, 100.0);
  s.repulsion_radius_m = p.get_in_range("escape_repulsion_radius_m", 0.0, 100.0);
  s.backoff_lookahead_m = p.get_positive("escape_backoff_lookahead_m");
  s.run_blocked_m = p.get_positive("escape_run_blocked_m");
  s.backoff_way_max_m = p.get_in_range("escape_backoff_way_max_m", 0.0, 100.0);
  s.backoff_way_after_m = p.get_in_range("escape_backoff_way_after_m", 0.0, 100.0);
  return s;
}

double StuckEscape::speed_mps() const {
  if (phase_ == EscapePhase::kBackOff) return s_.backoff_speed_mps;
  if (phase_ == EscapePhase::kAttempt && at_approach_) return s_.run_speed_mps;
  return s_.speed_mps;
}

const char* to_string(EscapePhase p) {
  switch (p) {
    case EscapePhase::kNone: return "none";
    case EscapePhase::kBackOff: return "back_off";
    case EscapePhase::kAttempt: return "attempt";
    case EscapePhase::kNoPassage: return "no_passage";
  }
  return "unknown";
}

StuckEscape::StuckEscape(const EscapeSettings& s) : s_(s) {
  // Every (sidestep, height change) pair up to the limits, cheapest first; the height range
  // is cut to the altitude limits at search time.
  const int nl = static_cast<int>(std::floor(s_.lateral_max_m / s_.lateral_step_m + 1e-9));
  const int nh = static_cast<int>(std::floor(
      std::max(s_.climb_m, s_.altitude_max_m - s_.altitude_min_m) / s_.height_step_m + 1e-9));
  for (int i = -nl; i <= nl; ++i)
    for (int j = -nh; j <= nh; ++j) {
      if (candidate_count_ == kMaxCandidates)
        throw ConfigError("mpc: escape candidate grid larger than " +
                          std::to_string(kMaxCandidates) +
                          " (raise escape_lateral_step_m or escape_height_step_m)");
      const double l = i * s_.lateral_step_m, h = j * s_.height_step_m;
      candidates_[candidate_count_++] = {l, h, std::abs(l) + std::abs(h)};
    }
  // Ties: level before climbing before descending, left before right (a fixed order).
  std::stable_sort(candidates_.begin(), candidates_.begin() + candidate_count_,
                   [](const Candidate& a, const Candidate& b) { return a.cost < b.cost; });
}

bool StuckEscape::segment_free(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double clearance,
                               const ObstacleSource& obstacles) const {
  const double len = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(len / s_.sample_m)));
  for (int i = 1; i <= n; ++i)
    if (obstacles.nearest_distance_within(a + (b - a) * (static_cast<double>(i) / n), clearance) <
        clearance)
      return false;
  return true;
}

static double distance_to_segment(const Eigen::Vector3d& q, const Eigen::Vector3d& a,
                                  const Eigen::Vector3d& b) {
  const Eigen::Vector3d d = b - a;
  const double l2 = d.squaredNorm();
  const double t = l2 > 0 ? std::clamp((q - a).dot(d) / l2, 0.0, 1.0) : 0.0;
  return (a + t * d - q).norm();
}

void StuckEscape::remember_blocking(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                    const ObstacleSource& obstacles) {
  // The obstacle point nearest the leg: when the camera has turned away again, the map no
  // longer holds it, but the ways through it are not free all the same.
  const double len = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(len / s_.sample_m)));
  double best = 1e300;
  Eigen::Vector3d at = b;
  for (int i = 0; i <= n; ++i) {
    Eigen::Vector3d q;
    double d = 0;
    if (obstacles.nearest_obstacles(a + (b - a) * (static_cast<double>(i) / n), 1, &q, &d) == 1 &&
        d < best) {
      best = d;
      at = q;
    }
  }
  if (best > 1e299) return;
  blocking_[blocking_head_] = at;
  blocking_head_ = (blocking_head_ + 1) % kMaxTried;
  blocking_count_ = std::min(blocking_count_ + 1, kMaxTried);
}

bool StuckEscape::clear_of_remembered(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                      double clearance_m) const {
  for (int i = 0; i < blocking_count_; ++i)
    if (distance_to_segment(blocking_[i], a, b) < clearance_m) return false;
  return true;
}

bool StuckEscape::leg_seen_blocked(const Eigen::Vector3d& p, const ObstacleSource& obstacles,
                                   Eigen::Vector3d* to) const {
  if (!at_approach_) {
    *to = approach_;
    return !segment_free(p, approach_, leg_clearance(p, obstacles), obstacles);
  }
  // The run: its next escape_attempt_m, against the vehicle's radius plus margin only (a
  // window passed off-centre stays free); a wall across it ends the attempt.
  const Eigen::Vector3d ahead = through_ - p;
  const double len = ahead.norm();
  if (len < 1e-6) return false;
  *to = p + ahead * (std::min(len, s_.attempt_m) / len);
  return !segment_free(p, *to, std::min(s_.run_blocked_m, leg_clearance(p, obstacles)), obstacles);
}

bool StuckEscape::tried(const Eigen::Vector3d& through) const {
  for (int i = 0; i < tried_count_; ++i)
    if ((tried_[i] - through).norm() < s_.tried_radius_m) return true;
  return false;
}

double StuckEscape::leg_clearance(const Eigen::Vector3d& p, const ObstacleSource& obstacles) const {
  // Next to an obstacle already, a way counts as free when it keeps the present distance.
  const double here = obstacles.nearest_distance_within(p, s_.clearance_m + 0.05);
  return std::min(s_.clearance_m, std::max(0.05, here - 0.05));
}

bool StuckEscape::choose_way(const Eigen::Vector3d& p, const Eigen::Vector3d& goal,
                             const ObstacleSource& obstacles, Eigen::Vector3d* approach,
                             Eigen::Vector3d* through, double* lateral_m, double* climb_m,
                             double best_goal_distance_m, double max_cost_m) {
  Eigen::Vector3d dir = goal - p;
  dir.z() = 0;
  const double horizontal = dir.norm();
  if (horizontal < 1e-6) return false;
  dir /= horizontal;
  // Past the best goal distance: a way back into the pocket the vehicle was stuck in ends
  // at the same wall, so it is not free.
  double run = s_.attempt_m;
  if (best_goal_distance_m >= 0)
    run = std::max(run, (goal - p).norm() - best_goal_distance_m + s_.attempt_m);
  run = std::min(run, horizontal);
  const Eigen::Vector3d left(-dir.y(), dir.x(), 0);
  const double clearance = leg_clearance(p, obstacles);
  for (int c = 0; c < candidate_count_; ++c) {
    const Candidate& k = candidates_[c];
    if (k.cost > max_cost_m + 1e-9) break;  // cheapest first
    const double z = p.z() + k.climb_m;
    if (k.climb_m > s_.climb_m + 1e-9 || z < s_.altitude_min_m || z > s_.altitude_max_m) continue;
    const Eigen::Vector3d a = p + k.lateral_m * left + Eigen::Vector3d(0, 0, k.climb_m);
    const Eigen::Vector3d b = a + run * dir;
    if (tried(b)) continue;
    if (!segment_free(a, b, s_.clearance_m, obstacles) ||
        !segment_free(p, a, clearance, obstacles) || !clear_of_remembered(p, a, clearance) ||
        !clear_of_remembered(a, b, s_.clearance_m))
      continue;
    *approach = a;
    *through = b;
    *lateral_m = k.lateral_m;
    *climb_m = k.climb_m;
    return true;
  }
  return false;
}

void StuckEscape::drop_breadcrumb(const Eigen::Vector3d& p) {
  if (crumb_count_ > 0) {
    const Eigen::Vector3d& last = crumbs_[(crumb_head_ + kMaxBreadcrumbs - 1) % kMaxBreadcrumbs];
    if ((p - last).norm() < 0.5) return;
  }
  ++crumbs_dropped_;
  crumbs_[crumb_head_] = p;
  crumb_head_ = (crumb_head_ + 1) % kMaxBreadcrumbs;
  crumb_count_ = std::min(crumb_count_ + 1, kMaxBreadcrumbs);
}

const Eigen::Vector3d& StuckEscape::crumb(int i) const {
  return crumbs_[(crumb_head_ + kMaxBreadcrumbs - i) % kMaxBreadcrumbs];
}

int StuckEscape::backoff_end(const Eigen::Vector3d& p, double beyond_best_m, double* path_m) const {
  // Walk the breadcrumbs back from the newest to the one dropped when the best goal
  // distance was reached (sliding along a wall moves away from the opening it met), then
  // beyond_best_m of flown path further back. The way from p to the path does not count:
  // after attempts p may lie anywhere (dead_end seed 1002 at 5 m/s, noisy: 2.3 m off the
  // path, a 4 m further back-off ended 0.8 m from it, "no passage" 17 s before the limit).
  const std::int64_t since_best = crumbs_dropped_ - best_crumb_;
  const int best = static_cast<int>(std::clamp<std::int64_t>(since_best + 1, 1, crumb_count_));
  Eigen::Vector3d at = p;
  double covered = 0, path = 0;
  int end = 0;
  for (int i = 1; i <= crumb_count_; ++i) {
    const Eigen::Vector3d& c = crumb(i);
    path += (c - at).norm();
    if (i > best) covered += (c - at).norm();
    at = c;
    end = i;
    if (i >= best && covered >= beyond_best_m) break;
  }
  if (path_m) *path_m = path;
  return end;
}

double StuckEscape::backoff_distance_m() const {
  return s_.backoff_m * std::pow(s_.backoff_growth, backoffs_);
}

void StuckEscape::start_backoff(double t_s, const Eigen::Vector3d& p) {
  phase_ = EscapePhase::kBackOff;
  double path = 0;
  backoff_end_ = backoff_end(p, backoff_distance_m(), &path);
  backoff_cursor_ = 0;
  backoff_path_m_ = path;
  backoff_start_ = p;
  advance_backoff(p);
  ++backoffs_;
  attempt_deadline_s_ = t_s + s_.backoff_timeout_s + path / s_.backoff_speed_mps;
}

void StuckEscape::advance_backoff(const Eigen::Vector3d& p) {
  // The target runs escape_backoff_lookahead_m of flown path ahead of the breadcrumb nearest
  // the vehicle, never straight across to the back-off point: the camera looks at the goal,
  // so what lies off the path behind the vehicle is not in the map (wall seed 1009 at
  // 5 m/s: a straight 10.6 m back-off cut across to a post). Round a corner the vehicle
  // cuts at most lookahead / (2 sqrt 2) off the path (0.53 m for 1.5 m at 90 deg).
  if (backoff_end_ == 0) {
    target_ = p;
    return;
  }
  backoff_cursor_ = std::max(backoff_cursor_, 1);
  while (backoff_cursor_ < backoff_end_ &&
         (crumb(backoff_cursor_ + 1) - p).norm() <= (crumb(backoff_cursor_) - p).norm())
    ++backoff_cursor_;
  int c = backoff_cursor_;
  for (double ahead = 0; c < backoff_end_ && ahead < s_.backoff_lookahead_m; ++c)
    ahead += (crumb(c + 1) - crumb(c)).norm();
  target_ = crumb(c);
}

bool StuckEscape::backoff_done(const Eigen::Vector3d& p) const {
  return (backoff_end_ == 0 || target_ == crumb(backoff_end_)) && (p - target_).norm() <= 0.5;
}

bool StuckEscape::out_of_time(double t_s) const {
  return (stuck_t_s_ >= 0 && t_s - stuck_t_s_ >= s_.max_time_s) ||
         t_s >= time_limit_s_ - s_.give_up_margin_s;
}

void StuckEscape::resume(double t_s, double goal_distance_m) {
  phase_ = EscapePhase::kNone;
  best_t_s_ = t_s;  // a fresh window; progress still counts against the best distance
  (void)goal_distance_m;
}

void StuckEscape::start_attempt(double t_s, const Eigen::Vector3d& p, const Eigen::Vector3d& goal,
                                double lateral, double climb) {
  ++attempts_;
  ++total_attempts_;
  if (tried_count_ < kMaxTried) tried_[tried_count_++] = through_;
  phase_ = EscapePhase::kAttempt;
  at_approach_ = false;
  // Sideways to the goal (the camera's view), the leg is flown looking along it.
  Eigen::Vector3d leg = target_ - p, to_goal = goal - p;
  leg.z() = 0;
  to_goal.z() = 0;
  const double cos_off = leg.norm() > 1e-9 && to_goal.norm() > 1e-9
                             ? leg.dot(to_goal) / (leg.norm() * to_goal.norm())
                             : 1.0;
  look_along_ = leg.norm() > s_.look_along_min_m && cos_off < std::cos(s_.look_along_rad);
  approach_ = target_;
  hold_ = p;
  turned_ = false;
  if (look_along_) {
    look_along_point_ = p + leg.normalized() * 1e3;
    leg_heading_rad_ = std::atan2(leg.y(), leg.x());
  }
  attempt_deadline_s_ = t_s + s_.attempt_timeout_s + (target_ - p).norm() / s_.speed_mps +
                        (through_ - target_).norm() / s_.run_speed_mps;
  std::snprintf(reason_.data(), reason_.size(),
                "mpc: escape attempt %d of %d: sidestep %+.1f m (+ = left), height %+.1f m, "
                "then %.1f m toward the goal",
                attempts_, s_.max_attempts, lateral, climb, (through_ - target_).norm());
  if (look_along_) target_ = hold_;  // turn first
}

EscapePhase StuckEscape::update(double t_s, const Eigen::Vector3d& p, const Eigen::Vector3d& goal,
                                const ObstacleSource& obstacles, bool* started) {
  *started = false;
  if (!s_.enabled || phase_ == EscapePhase::kNoPassage) return phase_;
  const double dist = (goal - p).norm();
  if (!initialised_) {
    initialised_ = true;
    best_goal_distance_m_ = dist;
    best_t_s_ = t_s;
  }
  if (dist < best_goal_distance_m_ - s_.progress_min_m) {
    best_goal_distance_m_ = dist;
    best_t_s_ = t_s;
    best_crumb_ = crumbs_dropped_;
    phase_ = EscapePhase::kNone;  // progress ends any escape; the next one starts afresh
    attempts_ = 0;
    backoffs_ = 0;
    stuck_t_s_ = -1;
  }
  // After an escape the flight's limit ends in "no passage" too: the goal was not reached
  // by any way tried (a timeout would hide that the vehicle had been stuck).
  if (phase_ == EscapePhase::kNone && total_attempts_ > 0 &&
      t_s >= time_limit_s_ - s_.give_up_margin_s) {
    phase_ = EscapePhase::kNoPassage;
    std::snprintf(reason_.data(), reason_.size(),
                  "mpc: no passage found: %d escape attempts, the goal not reached before the "
                  "flight's limit (%.1f m from the goal at t = %.1f s)",
                  total_attempts_, dist, t_s);
    phase_t_s_ = t_s;
    *started = true;
    return phase_;
  }
  if ((phase_ == EscapePhase::kBackOff || phase_ == EscapePhase::kAttempt) && out_of_time(t_s)) {
    phase_ = EscapePhase::kNoPassage;
    std::snprintf(reason_.data(), reason_.size(),
                  "mpc: no passage found: escape out of time after %d attempts (%.1f s since "
                  "stuck, %.1f m from the goal at t = %.1f s)",
                  attempts_, t_s - stuck_t_s_, dist, t_s);
    phase_t_s_ = t_s;
    *started = true;
    return phase_;
  }
  switch (phase_) {
    case EscapePhase::kNone:
      drop_breadcrumb(p);
      if (t_s - best_t_s_ < s_.stuck_window_s) break;
      if (stuck_t_s_ < 0) stuck_t_s_ = t_s;
      if (out_of_time(t_s)) {
        phase_ = EscapePhase::kNoPassage;
        std::snprintf(reason_.data(), reason_.size(),
                      "mpc: no passage found: stuck with no time left for an escape (%d "
                      "attempts, %.1f m from the goal at t = %.1f s)",
                      attempts_, dist, t_s);
      } else if (attempts_ >= s_.max_attempts) {
        phase_ = EscapePhase::kNoPassage;
        std::snprintf(reason_.data(), reason_.size(),
                      "mpc: no passage found: still no progress after %d escape attempts (%.1f m "
                      "from the goal at t = %.1f s)",
                      attempts_, dist, t_s);
      } else {
        start_backoff(t_s, p);
        std::snprintf(reason_.data(), reason_.size(),
                      "mpc: stuck: goal distance %.1f m not below %.1f m for %.1f s; backing off "
                      "%.1f m along the flown path",
                      dist, best_goal_distance_m_ - s_.progress_min_m, t_s - best_t_s_,
                      backoff_path_m_);
      }
      phase_t_s_ = t_s;
      *started = true;
      break;
    case EscapePhase::kBackOff: {
      advance_backoff(p);
      double lateral = 0, climb = 0;
      if (!backoff_done(p) && t_s < attempt_deadline_s_) {
        // Retracing a slide along a wall passes the opening the slide missed (the detour's
        // clearance is wider than a window): a cheap way seen free on the way is taken. Not
        // where the vehicle stopped: braking hard next to the wall, it sees little of it.
        if (s_.backoff_way_max_m > 0 && (p - backoff_start_).norm() >= s_.backoff_way_after_m &&
            choose_way(p, goal, obstacles, &target_, &through_, &lateral, &climb,
                       best_goal_distance_m_, s_.backoff_way_max_m)) {
          start_attempt(t_s, p, goal, lateral, climb);
          phase_t_s_ = t_s;
          *started = true;
        }
        break;
      }
      if (!choose_way(p, goal, obstacles, &target_, &through_, &lateral, &climb,
                      best_goal_distance_m_)) {
        // Nothing free from here (inside a pocket): further back along the flown path while
        // there is one.
        // Further than where the vehicle is now (it may have flown back with an attempt).
        double further = backoff_distance_m();
        int end = backoff_end(p, further, nullptr);
        const auto reaches_past_p = [&] { return end > 0 && (crumb(end) - p).norm() > 1.0; };
        for (int grown = 0; grown < 8 && !reaches_past_p() && end < crumb_count_; ++grown) {
          ++backoffs_;
          further = backoff_distance_m();
          end = backoff_end(p, further, nullptr);
        }
        if (reaches_past_p()) {
          start_backoff(t_s, p);
          std::snprintf(reason_.data(), reason_.size(),
                        "mpc: stuck: no untried free way here; backing off %.1f m along the "
                        "flown path (%.1f m past the best point)",
                        backoff_path_m_, further);
          phase_t_s_ = t_s;
          *started = true;
          break;
        }
        phase_ = EscapePhase::kNoPassage;
        std::snprintf(reason_.data(), reason_.size(),
                      "mpc: no passage found: no untried free sidestep or height within %.1f m / "
                      "+%.1f m after %d attempts (%.1f m from the goal at t = %.1f s)",
                      s_.lateral_max_m, s_.climb_m, attempts_, dist, t_s);
      } else {
        start_attempt(t_s, p, goal, lateral, climb);
      }
      phase_t_s_ = t_s;
      *started = true;
      break;
    }
    case EscapePhase::kAttempt: {
      Eigen::Vector3d blocked_to;
      if (t_s >= attempt_deadline_s_) {
        // Not through in time and no progress: the next way at once (no fresh window).
        best_t_s_ = t_s - s_.stuck_window_s;
        phase_ = EscapePhase::kNone;
      } else if (leg_seen_blocked(p, obstacles, &blocked_to)) {
        // The leg seen blocked on the way (the camera looks along a sideways leg, and along
        // the run; the candidate search knew only what the camera had seen): the next way
        // from here, as at the end of a back-off (a further back-off only when none is free).
        remember_blocking(p, blocked_to, obstacles);
        --attempts_;  // not flown: the next way is tried at once, not counted against the limit
        --total_attempts_;
        phase_ = EscapePhase::kBackOff;
        backoff_end_ = 0;
        backoff_cursor_ = 0;
        target_ = p;
        attempt_deadline_s_ = t_s;
      } else if (!at_approach_ && (p - approach_).norm() < 0.4) {
        at_approach_ = true;
        target_ = through_;
      } else if (!at_approach_) {
        // A sideways leg is flown once the camera looks along it (the vehicle holds where the
        // attempt began while it turns): flown before, it runs where the camera does not see.
        turned_ =
            turned_ || !look_along_ || !std::isfinite(yaw_rad_) ||
            std::abs(std::remainder(yaw_rad_ - leg_heading_rad_, 2 * M_PI)) < s_.look_along_rad;
        target_ = turned_ ? approach_ : hold_;
      } else if (at_approach_ && (p - target_).norm() < 0.7) {
        resume(t_s, dist);
      }
      break;
    }
    case EscapePhase::kNoPassage: break;
  }
  return phase_;
}

}  // namespace kestrel::mpc
