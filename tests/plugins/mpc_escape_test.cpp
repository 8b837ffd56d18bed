// The stuck escape (plugins/mpc/escape.hpp): detection only without progress, back-off
// along the flown path, ways through a window / under a beam, the tried memory, the
// altitude limits and the bounded end "no passage".
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "executive/base/error.hpp"
#include "plugins/mpc/escape.hpp"
#include "plugins/mpc/mpc_settings.hpp"

namespace {

using kestrel::mpc::EscapePhase;
using kestrel::mpc::EscapeSettings;
using kestrel::mpc::PointListSource;
using kestrel::mpc::StuckEscape;

const Eigen::Vector3d kGoal(30, 0, 1.5);

// Obstacle points on the plane x = wall_x (y in [-10, 10], z in [0, 6]) every 0.15 m,
// except inside the window |y - wy| < half, |z - wz| < half (half = 0: no window).
PointListSource wall(double wall_x, double wy, double wz, double half) {
  std::vector<Eigen::Vector3d> pts;
  for (double y = -10; y <= 10 + 1e-9; y += 0.15)
    for (double z = 0; z <= 6 + 1e-9; z += 0.15)
      if (!(std::abs(y - wy) < half && std::abs(z - wz) < half)) pts.emplace_back(wall_x, y, z);
  return PointListSource(pts, {});
}

// One 30 Hz step of the test vehicle from p toward `to`, at 2 m/s at most.
Eigen::Vector3d step_toward(const Eigen::Vector3d& p, const Eigen::Vector3d& to) {
  Eigen::Vector3d step = to - p;
  if (step.norm() > 2.0 / 30) step *= (2.0 / 30) / step.norm();
  return p + step;
}

EscapeSettings settings_from_yaml() {
  return kestrel::mpc::load_escape_settings(kestrel::mpc::mpc_default_params());
}

TEST(StuckEscape, NothingHappensWhileTheGoalComesCloser) {
  StuckEscape e(settings_from_yaml());
  const PointListSource none;
  bool started = false;
  for (int i = 0; i <= 600; ++i) {  // 20 s at 30 Hz, 0.5 m/s toward the goal
    const double t = i / 30.0;
    EXPECT_EQ(e.update(t, Eigen::Vector3d(0.5 * t, 0, 1.5), kGoal, none, &started),
              EscapePhase::kNone);
    EXPECT_FALSE(started);
  }
}

TEST(StuckEscape, NoProgressForTheWindowBacksOffAlongTheFlownPath) {
  EscapeSettings s = settings_from_yaml();
  s.backoff_way_max_m = 0;  // the map is empty: any way on the way back would be taken
  StuckEscape e(s);
  const PointListSource none;
  bool started = false;
  double t = 0;
  for (; t < 10; t += 1.0 / 30) e.update(t, Eigen::Vector3d(t, 0, 1.5), kGoal, none, &started);
  // Hover at x = 10 (sliding sideways would count the same: no goal distance gained).
  const Eigen::Vector3d p(10, 0, 1.5);
  const double stop = t;
  EscapePhase phase = EscapePhase::kNone;
  for (; phase == EscapePhase::kNone && t < stop + 10; t += 1.0 / 30)
    phase = e.update(t, p, kGoal, none, &started);
  EXPECT_EQ(phase, EscapePhase::kBackOff);
  EXPECT_TRUE(started);
  // The best distance was 20 m at x = 10 - 1 m of the threshold earlier: the window runs
  // from the last time the distance dropped by escape_progress_min_m (x = 9.x).
  EXPECT_GE(t - stop, s.stuck_window_s - 1.0 - 1e-6);
  EXPECT_LE(t - stop, s.stuck_window_s + 0.1);
  EXPECT_NE(std::string(e.reason()).find("backing off"), std::string::npos);
  // Back along the flown path (x decreasing) to the best point (x 9..10), then
  // escape_backoff_m further (breadcrumbs every 0.5 m): fly it.
  Eigen::Vector3d q = p;
  double lowest = q.x();
  for (int i = 0; i < 600 && phase == EscapePhase::kBackOff; ++i, t += 1.0 / 30) {
    EXPECT_NEAR(e.target().y(), 0, 1e-9);
    EXPECT_LE(e.target().x(), q.x() + 1e-9);  // never forward again
    q = step_toward(q, e.target());
    lowest = std::min(lowest, q.x());
    phase = e.update(t, q, kGoal, none, &started);
  }
  EXPECT_NE(phase, EscapePhase::kBackOff) << "the back-off never ended";
  EXPECT_GE(lowest, 10 - s.backoff_m - 1.5);
  EXPECT_LE(lowest, 10 - s.backoff_m + 0.6);
}

TEST(StuckEscape, FindsTheWindowAWallLeaves) {
  StuckEscape e(settings_from_yaml());
  const PointListSource w = wall(5.0, 2.0, 1.5, 0.8);  // 1.6 m window 2 m to the left
  Eigen::Vector3d a, b;
  double lateral = 0, climb = 0;
  ASSERT_TRUE(e.choose_way(Eigen::Vector3d(3, 0, 1.5), kGoal, w, &a, &b, &lateral, &climb));
  // The hole between the points is y 1.1..2.9, z 0.6..2.4: A keeps clearance 0.45 inside.
  EXPECT_NEAR(a.y(), 2.0, 0.9 - 0.45 + 1e-9);
  EXPECT_NEAR(a.z(), 1.5, 0.9 - 0.45 + 1e-9);
  EXPECT_GT(b.x(), 5.0);  // the straight run passes the wall
  EXPECT_GT(lateral, 0);  // left
  // No window: no way at the wall's height range within the ceiling.
  const PointListSource closed = wall(5.0, 0, 0, 0);
  EXPECT_FALSE(e.choose_way(Eigen::Vector3d(3, 0, 1.5), kGoal, closed, &a, &b, &lateral, &climb));
}

TEST(StuckEscape, ClimbsOrDescendsWithinTheAltitudeLimits) {
  // A beam across at z 1.2..1.8 (points every 0.1 m): the way is under or over it.
  std::vector<Eigen::Vector3d> pts;
  for (double y = -12; y <= 12; y += 0.1)
    for (double z = 1.2; z <= 1.8 + 1e-9; z += 0.1) pts.emplace_back(5, y, z);
  const PointListSource beam(pts, {});
  EscapeSettings s = settings_from_yaml();
  StuckEscape e(s);
  Eigen::Vector3d a, b;
  double lateral = 0, climb = 0;
  ASSERT_TRUE(e.choose_way(Eigen::Vector3d(3, 0, 1.5), kGoal, beam, &a, &b, &lateral, &climb));
  EXPECT_EQ(lateral, 0.0);
  EXPECT_TRUE(a.z() <= 1.2 - 0.45 + 1e-9 || a.z() >= 1.8 + 0.45 - 1e-9) << a.z();
  EXPECT_GE(a.z(), s.altitude_min_m - 1e-9);
  // Floor 1.0 m and ceiling 2.0 m: neither under nor over fits.
  s.altitude_min_m = 1.0;
  s.altitude_max_m = 2.0;
  StuckEscape low(s);
  EXPECT_FALSE(low.choose_way(Eigen::Vector3d(3, 0, 1.5), kGoal, beam, &a, &b, &lateral, &climb));
}

// Stuck in front of a wall the map does not show (every way looks free, none works):
// bounded attempts, each a way not tried before, then "no passage" (and it stays there).
TEST(StuckEscape, UnpassableWallEndsInNoPassageAfterBoundedDifferentAttempts) {
  EscapeSettings s = settings_from_yaml();
  s.max_time_s = 1e6;  // the attempt count ends it here (the time budget: below)
  StuckEscape e(s);
  const PointListSource closed;
  bool started = false;
  double t = 0;
  Eigen::Vector3d p(0, 0, 1.5);
  std::vector<Eigen::Vector3d> targets;
  EscapePhase phase = EscapePhase::kNone;
  for (; t < 300 && phase != EscapePhase::kNoPassage; t += 1.0 / 30) {
    // The vehicle: approaches up to 4 m, then flies where the escape says, 2 m/s, but
    // cannot pass x = 4.4 (the wall).
    Eigen::Vector3d to = phase == EscapePhase::kNone ? kGoal : e.target();
    p = step_toward(p, to);
    p.x() = std::min(p.x(), 4.4);
    phase = e.update(t, p, kGoal, closed, &started);
    if (started && phase == EscapePhase::kAttempt) targets.push_back(e.target());
  }
  EXPECT_EQ(phase, EscapePhase::kNoPassage);
  EXPECT_EQ(e.attempts(), s.max_attempts);
  EXPECT_EQ(static_cast<int>(targets.size()), s.max_attempts);
  EXPECT_NE(std::string(e.reason()).find("no passage found"), std::string::npos);
  EXPECT_LT(t, 120.0);  // bounded: window + attempts x (back-off + attempt) timeouts
  for (std::size_t i = 0; i < targets.size(); ++i)
    for (std::size_t j = 0; j < i; ++j) EXPECT_GT((targets[i] - targets[j]).norm(), 1e-6);
  EXPECT_EQ(e.update(t, p, kGoal, closed, &started), EscapePhase::kNoPassage);
  EXPECT_FALSE(started);
}

// The vehicle of the tests below: toward `to` at 2 m/s, but never closer than 0.3 m to an
// obstacle point (it stops instead, as the MPC's brake does).
Eigen::Vector3d fly_toward(const Eigen::Vector3d& p, const Eigen::Vector3d& to,
                           const PointListSource& obstacles) {
  const Eigen::Vector3d next = step_toward(p, to);
  return obstacles.nearest_distance(next) < 0.3 ? p : next;
}

// Distance from p to the polyline through `corners`.
double distance_to_path(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& corners) {
  double best = 1e9;
  for (std::size_t i = 0; i + 1 < corners.size(); ++i) {
    const Eigen::Vector3d a = corners[i], d = corners[i + 1] - a;
    const double t = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (a + t * d - p).norm());
  }
  return best;
}

// The vehicle met the wall at (10, 0) and slid 3 m along it: the back-off follows the
// flown L-shaped path back round its corner (the known free space), not the 3.6 m chord
// to the back-off point, which passes 1.7 m from the corner through space the camera,
// looking at the goal, does not see (wall scene seed 1009 at 5 m/s: a post there).
TEST(StuckEscape, TheBackOffFollowsTheFlownPathRoundItsCorners) {
  EscapeSettings s = settings_from_yaml();
  s.backoff_way_max_m = 0;  // the map is empty: any way on the way back would be taken
  StuckEscape e(s);
  const PointListSource none;
  const std::vector<Eigen::Vector3d> flown = {{0, 0, 1.5}, {10, 0, 1.5}, {10, 3, 1.5}};
  bool started = false;
  double t = 0;
  Eigen::Vector3d p = flown[0];
  for (; p.x() < 10; t += 1.0 / 30) {
    p.x() = std::min(10.0, p.x() + 2.0 / 30);
    e.update(t, p, kGoal, none, &started);
  }
  EscapePhase phase = EscapePhase::kNone;
  for (; phase == EscapePhase::kNone && t < 20; t += 1.0 / 30) {
    p.y() = std::min(3.0, p.y() + 1.0 / 30);  // sliding along the wall, away from the goal
    phase = e.update(t, p, kGoal, none, &started);
  }
  ASSERT_EQ(phase, EscapePhase::kBackOff);
  ASSERT_GT(p.y(), 2.0);
  double worst = 0;
  Eigen::Vector3d lowest = p;
  for (int i = 0; i < 300 && phase == EscapePhase::kBackOff; ++i, t += 1.0 / 30) {
    p = fly_toward(p, e.target(), none);
    worst = std::max(worst, distance_to_path(p, flown));
    if (p.x() < lowest.x()) lowest = p;
    phase = e.update(t, p, kGoal, none, &started);
  }
  EXPECT_NE(phase, EscapePhase::kBackOff) << "the back-off never ended";
  EXPECT_LT(lowest.x(), 10 - s.backoff_m + 0.6);  // it got past the corner, to the back-off point
  // escape_backoff_lookahead_m / (2 sqrt 2) round the 90 deg corner, plus the 0.5 m crumbs.
  EXPECT_LT(worst, 0.6) << "cut across the corner";
}

// A U pocket open toward the start (inner y -2..2, x 4..10, walls to z = 6, above the
// ceiling): the first back-off is still inside it, every way from there ends at a wall, so
// the escape backs off further (escape_backoff_growth) until outside, then goes around it
// (not back in: a way must reach past the best goal distance), and the vehicle gets past.
PointListSource u_pocket() {
  std::vector<Eigen::Vector3d> pts;
  for (double z = 0; z <= 6 + 1e-9; z += 0.15) {
    for (double x = 4; x <= 10 + 1e-9; x += 0.15) {
      pts.emplace_back(x, -2, z);
      pts.emplace_back(x, 2, z);
    }
    for (double y = -2; y <= 2 + 1e-9; y += 0.15) pts.emplace_back(10, y, z);
  }
  return PointListSource(pts, {});
}

TEST(StuckEscape, DeadEndPocketIsLeftAndPassed) {
  const PointListSource pocket = u_pocket();
  const EscapeSettings s = settings_from_yaml();
  StuckEscape e(s);
  bool started = false;
  Eigen::Vector3d p(0, 0, 1.5);
  EscapePhase phase = EscapePhase::kNone;
  int backoffs = 0;
  double t = 0;
  for (; t < 60 && phase != EscapePhase::kNoPassage && p.x() < 12; t += 1.0 / 30) {
    p = fly_toward(p, phase == EscapePhase::kNone ? kGoal : e.target(), pocket);
    phase = e.update(t, p, kGoal, pocket, &started);
    if (started && phase == EscapePhase::kBackOff) ++backoffs;
    if (started && phase == EscapePhase::kAttempt) {
      // A way around: its approach point is outside the pocket's mouth, beside a side wall.
      EXPECT_GE(std::abs(e.approach().y()), 2.0 + s.clearance_m - 1e-9) << e.reason();
      EXPECT_LT(e.approach().x(), 4.0) << e.reason();
    }
  }
  EXPECT_NE(phase, EscapePhase::kNoPassage) << e.reason();
  EXPECT_GE(p.x(), 12.0) << "stuck at " << p.transpose();
  EXPECT_GE(backoffs, 2);  // the first back-off (2 m) was still inside the pocket
  EXPECT_LE(t, 3 + s.max_time_s + 10);
}

// The same pocket, the first back-off flown 0.8 m above the flown path (as after a climb
// that was dropped): the further back-off is measured along the path from the best point,
// not from where the vehicle is, so it goes on out of the pocket. With the way from the
// vehicle to the path counted, it ended next to the vehicle for 3 of these 11 stops (dead_end
// seed 1002 at 5 m/s, noisy: 0.8 m from it, "no passage" 17 s before the flight's limit).
TEST(StuckEscape, AFurtherBackOffIsMeasuredAlongThePathNotFromTheVehicle) {
  const PointListSource pocket = u_pocket();
  // Stops at 0.2 m steps: wherever the last best distance and the last breadcrumb fall.
  for (double stop_x = 8.6; stop_x < 9.7; stop_x += 0.1) {
    StuckEscape e(settings_from_yaml());
    bool started = false;
    Eigen::Vector3d p(0, 0, 1.5);
    EscapePhase phase = EscapePhase::kNone;
    std::vector<EscapePhase> starts;
    double t = 0;
    for (; t < 60 && phase != EscapePhase::kNoPassage && starts.size() < 2; t += 1.0 / 30) {
      if (phase == EscapePhase::kNone) {
        p.x() = std::min(stop_x, p.x() + 0.2);
      } else {
        p = fly_toward(p, e.target() + Eigen::Vector3d(0, 0, 0.8), pocket);
      }
      phase = e.update(t, p, kGoal, pocket, &started);
      if (started) starts.push_back(phase);
    }
    ASSERT_EQ(starts.size(), 2u) << "stop " << stop_x << ": " << e.reason();
    EXPECT_EQ(starts[0], EscapePhase::kBackOff);
    EXPECT_EQ(starts[1], EscapePhase::kBackOff) << "stop " << stop_x << ": " << e.reason();
    EXPECT_LT(e.target().x(), p.x() - 1.0) << "stop " << stop_x << ": goes nowhere";
  }
}

// Inside a U pocket (inner y -3..3, x 4..10) whose side walls the camera, looking at the
// goal, never saw (dead_end scene seeds 1001/1002 at 10 m/s, noisy): the cheapest way the
// map shows is a sidestep through a side wall. That leg is flown with the camera along it
// (not at the goal: 90 deg off the view), and once the camera shows the wall the attempt
// is dropped at once instead of flying on into the wall until its timeout.
TEST(StuckEscape, ASidestepIntoAnUnseenWallIsFlownLookingAlongItAndDropped) {
  std::vector<Eigen::Vector3d> back, sides;
  for (double z = 0; z <= 6 + 1e-9; z += 0.15) {
    for (double y = -3; y <= 3 + 1e-9; y += 0.15) back.emplace_back(10, y, z);
    for (double x = 4; x <= 10 + 1e-9; x += 0.15) {
      sides.emplace_back(x, -3, z);
      sides.emplace_back(x, 3, z);
    }
  }
  std::vector<Eigen::Vector3d> all = back;
  all.insert(all.end(), sides.begin(), sides.end());
  const PointListSource seen(back, {}), truth(all, {});
  const EscapeSettings s = settings_from_yaml();
  StuckEscape e(s);
  bool started = false;
  Eigen::Vector3d p(0, 0, 1.5);
  EscapePhase phase = EscapePhase::kNone;
  double t = 0;
  for (; t < 30 && !(started && phase == EscapePhase::kAttempt); t += 1.0 / 30) {
    p = fly_toward(p, phase == EscapePhase::kNone ? kGoal : e.target(), truth);
    phase = e.update(t, p, kGoal, seen, &started);
  }
  ASSERT_EQ(phase, EscapePhase::kAttempt) << e.reason();
  ASSERT_GT(p.x(), 4.5) << "the back-off left the pocket: no sidestep through a side wall";
  const Eigen::Vector3d leg = e.approach() - p;
  ASSERT_GT(std::abs(leg.y()), 3.0 - std::abs(p.y())) << "the way does not cross a side wall";
  // The camera looks along the sideways leg, not at the goal.
  const Eigen::Vector3d look = e.look_at(kGoal) - p;
  EXPECT_NEAR(std::atan2(look.y(), look.x()), std::atan2(leg.y(), leg.x()), 1e-6);
  // Turning first: the vehicle holds where the attempt began until the camera looks along.
  e.observe_yaw(0.0);  // still toward the goal
  phase = e.update(t, p, kGoal, seen, &started);
  EXPECT_EQ(e.target(), p);
  e.observe_yaw(std::atan2(leg.y(), leg.x()));
  phase = e.update(t, p, kGoal, seen, &started);
  EXPECT_EQ(e.target(), e.approach());
  // A step along the leg, then the camera shows the wall: the attempt is over.
  p = fly_toward(p, e.target(), truth);
  phase = e.update(t, p, kGoal, seen, &started);
  EXPECT_EQ(phase, EscapePhase::kAttempt);
  phase = e.update(t + 1.0 / 30, p, kGoal, truth, &started);
  EXPECT_NE(phase, EscapePhase::kAttempt) << "flies on toward " << e.target().transpose();
  // The straight run after a sidestep, and the back-off, keep the camera on the goal.
  EXPECT_EQ(e.look_at(kGoal), kGoal);
}

// The test vehicle of the wall-slide tests, one 30 Hz step: toward `slide_start`, then
// sliding along the wall (+y) at 3 m/s, and once the escape runs, toward its target.
Eigen::Vector3d slide_step(const Eigen::Vector3d& p, EscapePhase phase, const StuckEscape& e,
                           const Eigen::Vector3d& slide_start, const PointListSource& truth) {
  if (phase != EscapePhase::kNone) return fly_toward(p, e.target(), truth);
  if (p.x() < slide_start.x()) return fly_toward(p, slide_start, truth);
  return p + Eigen::Vector3d(0, 3.0 / 30, 0);
}

EscapeSettings settings_with_backoff_way_max(double m) {
  EscapeSettings s = settings_from_yaml();
  s.backoff_way_max_m = m;
  return s;
}

// The wall with a 1.6 m window at y 4.2..5.8 the MPC's detour (0.8 m clearance) slides past
// at 3 m/s (noisy wall scene seed 1001 at 5 m/s). The map holds only the wall within 2.5 m
// to either side of the vehicle (a camera 0.5 m from the wall). Backing off retraces the
// slide past the window, in view: that way is taken there. With the check off, the back-off
// ends 2 m in front of the wall beside the start, where the cheapest way the map shows free
// runs through the unseen wall, not the window.
TEST(StuckEscape, ABackOffRetracingASlideTakesTheWindowItPasses) {
  std::vector<Eigen::Vector3d> wall_pts;
  for (double y = -12; y <= 12 + 1e-9; y += 0.15)
    for (double z = 0; z <= 6 + 1e-9; z += 0.15)
      if (!(std::abs(y - 5.0) < 0.8 && std::abs(z - 1.5) < 0.8)) wall_pts.emplace_back(10, y, z);
  const PointListSource truth(wall_pts, {});
  const Eigen::Vector3d goal(200, 0, 1.5);  // far: the straight runs are square to the wall
  auto seen_from = [&](const Eigen::Vector3d& p) {
    std::vector<Eigen::Vector3d> in_view;
    for (const auto& q : wall_pts)
      if (std::abs(q.y() - p.y()) < 2.5) in_view.push_back(q);
    return PointListSource(in_view, {});
  };
  bool ran_at_run_speed = false;
  // slide_z: the height of the approach and the slide (a 3-D detour may have climbed).
  auto first_attempt = [&](double backoff_way_max_m, double slide_z, Eigen::Vector3d* approach,
                           bool* from_backoff, Eigen::Vector3d* end) {
    const EscapeSettings s = settings_with_backoff_way_max(backoff_way_max_m);
    StuckEscape e(s);
    bool started = false;
    Eigen::Vector3d p(0, 0, 1.5);
    EscapePhase phase = EscapePhase::kNone, before = EscapePhase::kNone;
    double t = 0;
    bool found = false;
    for (; t < 40 && phase != EscapePhase::kNoPassage && p.x() < 12; t += 1.0 / 30) {
      p = slide_step(p, phase, e, Eigen::Vector3d(9.5, 0, slide_z), truth);
      before = phase;
      phase = e.update(t, p, goal, seen_from(p), &started);
      // Back along the flown path and on the straight run faster than on a sidestep.
      if (phase == EscapePhase::kBackOff) {
        EXPECT_EQ(e.speed_mps(), s.backoff_speed_mps);
      } else if (phase == EscapePhase::kAttempt && e.speed_mps() == s.run_speed_mps) {
        ran_at_run_speed = true;
      } else if (phase == EscapePhase::kAttempt) {
        EXPECT_EQ(e.speed_mps(), s.speed_mps);
      }
      if (started && phase == EscapePhase::kAttempt && !found) {
        found = true;
        *approach = e.approach();
        *from_backoff = before == EscapePhase::kBackOff && e.attempts() == 1;
      }
    }
    *end = p;
  };
  Eigen::Vector3d a, end;
  bool from_backoff = false;
  // The first way is taken from the back-off and is the window: the hole between the points
  // is y 4.2..5.85, z 0.75..2.25, and A keeps the clearance inside it.
  auto expect_through_the_window_from_the_backoff = [&](double slide_z) {
    SCOPED_TRACE(slide_z);
    first_attempt(settings_from_yaml().backoff_way_max_m, slide_z, &a, &from_backoff, &end);
    EXPECT_TRUE(from_backoff);
    EXPECT_GE(a.y(), 4.2 + 0.45 - 0.01) << "the first way is not the window";
    EXPECT_LE(a.y(), 5.85 - 0.45 + 0.01) << "the first way is not the window";
    EXPECT_NEAR(a.z(), 1.5, 0.8 - 0.45 + 1e-9);
    EXPECT_GE(end.x(), 12.0) << "not through the window: " << end.transpose();
  };
  expect_through_the_window_from_the_backoff(1.5);
  EXPECT_TRUE(ran_at_run_speed);
  first_attempt(0.0, 1.5, &a, &from_backoff, &end);
  EXPECT_GT(std::abs(a.y() - 5.0), 0.8) << "the window is found anyway: the test shows nothing";
  // A slide 1.6 m above the window's centre (noisy wall seed 1003 at 5 m/s slid at 3.2 m
  // after a climb): mpc.yaml's 1.5 m of sidestep + height change reach down to the window.
  expect_through_the_window_from_the_backoff(3.1);
  // 1 m (the earlier value) does not reach it from there.
  first_attempt(1.0, 3.1, &a, &from_backoff, &end);
  EXPECT_FALSE(from_backoff && std::abs(a.y() - 5.0) < 0.8 && std::abs(a.z() - 1.5) < 0.8)
      << "1 m reaches the window from 1.6 m above: the case shows nothing";
}

// The time budget: "no passage" at the latest escape_max_time_s after the stuck detection,
// and escape_give_up_margin_s before the flight's limit when that comes first.
TEST(StuckEscape, EndsInNoPassageWithinItsTimeBudgetAndBeforeTheFlightLimit) {
  const EscapeSettings s = settings_from_yaml();
  const PointListSource closed;  // the wall the map does not show: every way fails
  for (const double limit : {1e9, 20.0}) {
    StuckEscape e(s);
    e.set_time_limit(limit);
    bool started = false;
    double t = 0, stuck_t = -1;
    Eigen::Vector3d p(0, 0, 1.5);
    EscapePhase phase = EscapePhase::kNone;
    for (; t < 300 && phase != EscapePhase::kNoPassage; t += 1.0 / 30) {
      Eigen::Vector3d to = phase == EscapePhase::kNone ? kGoal : e.target();
      p = step_toward(p, to);
      p.x() = std::min(p.x(), 4.4);
      phase = e.update(t, p, kGoal, closed, &started);
      if (started && stuck_t < 0) stuck_t = t;
    }
    ASSERT_EQ(phase, EscapePhase::kNoPassage) << limit;
    EXPECT_NE(std::string(e.reason()).find("out of time"), std::string::npos) << e.reason();
    EXPECT_LE(t, std::min(stuck_t + s.max_time_s, limit - s.give_up_margin_s) + 0.1) << limit;
    EXPECT_GE(t, std::min(stuck_t + s.max_time_s, limit - s.give_up_margin_s) - 0.1) << limit;
    EXPECT_LT(e.attempts(), s.max_attempts);  // the budget, not the count, ended it
  }
}

// After an escape the vehicle creeps on (progress, never stuck again) but does not reach
// the goal: "no passage" escape_give_up_margin_s before the flight's limit, not a timeout.
// Without an escape in the flight the limit is left to the collision monitor.
TEST(StuckEscape, AFlightThatEscapedEndsInNoPassageBeforeItsLimit) {
  const EscapeSettings s = settings_from_yaml();
  const PointListSource none;
  for (const bool gets_stuck : {true, false}) {
    StuckEscape e(s);
    const double limit = 40.0;
    e.set_time_limit(limit);
    bool started = false, released = !gets_stuck;
    Eigen::Vector3d p(0, 0, 1.5);
    EscapePhase phase = EscapePhase::kNone;
    double t = 0;
    for (; t < limit && phase != EscapePhase::kNoPassage; t += 1.0 / 30) {
      if (released) {
        p.x() += 0.4 / 30;  // 1 m per 2.5 s: progress within every 3 s window
      } else {
        Eigen::Vector3d to = phase == EscapePhase::kNone ? kGoal : e.target();
        p = step_toward(p, to);
        p.x() = std::min(p.x(), 4.4);
      }
      phase = e.update(t, p, kGoal, none, &started);
      if (started && phase == EscapePhase::kAttempt) released = true;
    }
    if (gets_stuck) {
      EXPECT_EQ(phase, EscapePhase::kNoPassage);
      EXPECT_NEAR(t, limit - s.give_up_margin_s, 0.1);
      EXPECT_NE(std::string(e.reason()).find("flight's limit"), std::string::npos) << e.reason();
    } else {
      EXPECT_EQ(phase, EscapePhase::kNone);
      EXPECT_EQ(e.total_attempts(), 0);
    }
  }
}

TEST(StuckEscape, BadParametersAreRefused) {
  kestrel::Params p = kestrel::mpc::mpc_default_params();
  p = kestrel::Params::overlay(
      p, kestrel::Params::from_text("escape_altitude_max_m: 0.1\n", "test.yaml"));
  EXPECT_THROW(kestrel::mpc::load_escape_settings(p), kestrel::ConfigError);
}

// The other side of the back-off's way budget: a solid wall, slid along 2 m in front of it,
// where the camera's vertical half field of view (36.9 deg) shows +-1.5 m of it. The map
// holds only that band (and 2.5 m to either side). A way climbing 2 m runs above the band,
// through wall the map does not hold, and looks free (gt wall seeds 1000, 1001, 1003, 1005
// and 1007 at 5 m/s took one with a 2 m budget); a 1.5 m climb passes 0.15 m from the band's
// top row and is seen blocked. So mpc.yaml's 1.5 m takes no way on this back-off.
TEST(StuckEscape, ABackOffWayBudgetStaysWithinWhatTheCameraSeesOfTheWall) {
  std::vector<Eigen::Vector3d> wall_pts;
  for (double y = -12; y <= 12 + 1e-9; y += 0.15)
    for (double z = 0; z <= 6 + 1e-9; z += 0.15) wall_pts.emplace_back(10, y, z);
  const PointListSource truth(wall_pts, {});
  const Eigen::Vector3d goal(200, 0, 1.5);
  const double tan_half_fov = 240.0 / 320.0;  // camera.yaml: cy / fy
  auto seen_from = [&](const Eigen::Vector3d& p) {
    std::vector<Eigen::Vector3d> in_view;
    for (const auto& q : wall_pts)
      if (std::abs(q.y() - p.y()) < 2.5 && std::abs(q.z() - p.z()) < tan_half_fov * (q.x() - p.x()))
        in_view.push_back(q);
    return PointListSource(in_view, {});
  };
  // The approach height of the way taken on the back-off's retrace of the slide, 2 m in
  // front of the wall (-inf: none; the back-off then goes on past the slide's start).
  auto way_taken_on_the_slide = [&](double backoff_way_max_m) {
    StuckEscape e(settings_with_backoff_way_max(backoff_way_max_m));
    bool started = false;
    Eigen::Vector3d p(0, 0, 1.5);
    EscapePhase phase = EscapePhase::kNone, before = EscapePhase::kNone;
    for (double t = 0; t < 30 && phase != EscapePhase::kNoPassage; t += 1.0 / 30) {
      p = slide_step(p, phase, e, Eigen::Vector3d(8.0, 0, 1.5), truth);  // 2 m from the wall
      before = phase;
      phase = e.update(t, p, goal, seen_from(p), &started);
      if (started && before == EscapePhase::kBackOff && phase == EscapePhase::kAttempt)
        return p.x() > 7.9 ? e.approach().z() : -std::numeric_limits<double>::infinity();
    }
    return -std::numeric_limits<double>::infinity();
  };
  ASSERT_NEAR(settings_from_yaml().backoff_way_max_m, 1.5, 1e-12) << "mpc.yaml's value";
  EXPECT_EQ(way_taken_on_the_slide(1.5), -std::numeric_limits<double>::infinity())
      << "a way through the wall was taken during the back-off";
  EXPECT_GE(way_taken_on_the_slide(2.0), 1.5 + 2.0 - 1e-9)
      << "2 m takes no climb above the band: the case shows nothing";
}

}  // namespace
