// MPC solve-time benchmarks (docs/mpc.md has the numbers and the command).
//   Reference/*: the reference scenario (start (0,0,1) at rest, goal (5,0.1,1),
//     100 points on a vertical cylinder of radius 0.1 m at (1,0), straight-line waypoints,
//     100 warm-up solves then 200 timed warm-started solves of the same NLP).
//   Forest/*: closed-loop flight through a pillar field with M = 1, 3, 5 nearest points,
//     with and without edge adjustment (the paper's Fig. 9), one plan() per step.
//   HardStep/*: closed loop into a wall with a 1.6 m window (the stuck escape: back off,
//     attempts) and at a beam across the course (the 3-D detour), the MPC plugin's step
//     (escape update + plan()); counters for all steps and for the escape / 3-D ones.
// Each benchmark runs its whole sequence once and reports median / p90 / p99 (ms) and
// iterations as counters; google-benchmark's own time column is the whole sequence.
#include <benchmark/benchmark.h>
#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <random>
#include <vector>

#include "bench/multiple_shooting_nlp.hpp"
#include "models/obstacle_map/obstacle_map.hpp"
#include "models/point_mass/point_mass.hpp"
#include "plugins/mpc/escape.hpp"
#include "plugins/mpc/map_source.hpp"
#include "plugins/mpc/mpc_planner.hpp"

namespace {

using namespace kestrel;
using namespace kestrel::mpc;
using models::State;

// Thread CPU time: this shared 2-core machine runs other builds at the same time, so wall
// time measures their load too; CPU time of this thread is what the solve costs.
double thread_cpu_ms() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const auto i = static_cast<std::size_t>(pos);
  const double f = pos - i;
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

void report(benchmark::State& st, const std::vector<double>& ms, const std::vector<double>& iters,
            const std::vector<double>& wall_ms) {
  st.counters["wall_median_ms"] = percentile(wall_ms, 0.5);
  st.counters["median_ms"] = percentile(ms, 0.5);
  st.counters["p90_ms"] = percentile(ms, 0.9);
  st.counters["p99_ms"] = percentile(ms, 0.99);
  double s = 0;
  for (double i : iters) s += i;
  st.counters["iter_mean"] = s / iters.size();
  st.counters["iter_median"] = percentile(iters, 0.5);
}

// Defaults, then `overrides_yaml`, then the YAML in $KESTREL_BENCH_MPC_SET (experiments,
// e.g. KESTREL_BENCH_MPC_SET='{requery_tolerance_m: 0.1}').
// The drag feed-forward is off: these closed loops fly the planner's own drag-free model.
MpcSettings settings_from(const char* overrides_yaml) {
  Params p =
      Params::overlay(mpc_default_params(),
                      Params::from_text("drag_compensation_per_s: [0.0, 0.0, 0.0]", "<bench>"));
  if (overrides_yaml && *overrides_yaml)
    p = Params::overlay(p, Params::from_text(overrides_yaml, "<bench>"));
  if (const char* env = std::getenv("KESTREL_BENCH_MPC_SET"))
    p = Params::overlay(p, Params::from_text(env, "KESTREL_BENCH_MPC_SET"));
  return load_mpc_settings(p);
}

std::vector<Eigen::Vector3d> cylinder(double cx, double cy, double r, double z0, double z1, int nh,
                                      int na, double a1) {
  std::vector<Eigen::Vector3d> pts;
  for (int h = 0; h < nh; ++h)
    for (int a = 0; a < na; ++a) {
      const double t = a1 * a / (na - 1);  // numpy.linspace(0, a1, na): both ends included
      pts.emplace_back(cx + r * std::cos(t), cy + r * std::sin(t), z0 + (z1 - z0) * h / (nh - 1));
    }
  return pts;
}

State rest_at(const Eigen::Vector3d& p) {
  State x = State::Zero();
  x.segment<3>(models::kPx) = p;
  x(models::kAz) = 9.81;
  return x;
}

// The reference scenario. `full_step`: the whole plan() (waypoints, queries, up to
// max_rounds solves, shifted warm start); otherwise one NLP solve of the fixed problem
// warm-started from the previous solution (what the reference script times).
void run_reference(benchmark::State& st, const char* overrides, bool full_step, bool cold = false) {
  const MpcSettings s = settings_from(overrides);
  const PointListSource src(cylinder(1, 0, 0.1, 0, 3, 10, 10, 2 * 3.14), {});
  const State x0 = rest_at({0, 0, 1});
  const Eigen::Vector3d goal(5, 0.1, 1);
  std::vector<double> ms, iters, wall;
  double clearance = 0;
  int fallbacks = 0, rounds = 0;
  for (auto _ : st) {
    MpcPlanner planner(s);
    PlanResult r;
    planner.plan(x0, goal, s.speed_mps, src, r);  // sets up the problem at the straight line
    for (int i = 0; i < 300; ++i) {
      int it = 0;
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = thread_cpu_ms();
      if (full_step) {
        planner.plan(x0, goal, s.speed_mps, src, r);
        it = r.iterations;
        rounds += i >= 100 ? r.rounds : 0;
        fallbacks += i >= 100 && r.fallback != msg::MpcFallback::kNone;
      } else {
        CondensedMpcNlp& nlp = planner.nlp();
        NlpIterate& start = nlp.start();
        const NlpIterate& res = nlp.result();
        if (cold) {  // from hover, no duals: what one solve costs when it has work to do
          const int nb = nlp.blocks();
          for (int j = 0; j < nb; ++j) {
            start.u[CondensedMpcNlp::var(0, j, nb)] = 0;
            start.u[CondensedMpcNlp::var(1, j, nb)] = 0;
            start.u[CondensedMpcNlp::var(2, j, nb)] = 9.81;
          }
          start.has_duals = false;
          planner.solve_current(false, &it);
        } else {  // from the previous solution, primal and dual
          std::copy(res.u.begin(), res.u.end(), start.u.begin());
          std::copy(res.z_lower.begin(), res.z_lower.end(), start.z_lower.begin());
          std::copy(res.z_upper.begin(), res.z_upper.end(), start.z_upper.begin());
          std::copy(res.lambda.begin(), res.lambda.end(), start.lambda.begin());
          start.has_duals = true;
          planner.solve_current(true, &it);
        }
      }
      const double c = thread_cpu_ms() - c0;
      const double t =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      if (i >= 100) {
        ms.push_back(c);
        wall.push_back(t);
        iters.push_back(it);
      }
    }
    std::vector<State> xs(planner.nlp().horizon() + 1);
    planner.nlp().predict(planner.nlp().result().u.data(), xs.data());
    clearance = 1e9;
    for (std::size_t k = 1; k < xs.size(); ++k)
      clearance = std::min(clearance, src.nearest_distance(xs[k].segment<3>(models::kPx)));
  }
  report(st, ms, iters, wall);
  st.counters["clearance_m"] = clearance;
  if (full_step) {
    st.counters["rounds_mean"] = rounds / 200.0;
    st.counters["fallbacks"] = fallbacks;
  }
}

void BM_Reference_Solve(benchmark::State& st) { run_reference(st, "", false); }
void BM_Reference_Step(benchmark::State& st) { run_reference(st, "", true); }
void BM_Reference_Solve_r05(benchmark::State& st) {
  run_reference(st, "repulsion_radius_m: 0.5", false);
}
void BM_Reference_Step_r05(benchmark::State& st) {
  run_reference(st, "repulsion_radius_m: 0.5", true);
}
void BM_Reference_Solve_Cold(benchmark::State& st) { run_reference(st, "", false, true); }
BENCHMARK(BM_Reference_Solve)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Reference_Solve_Cold)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Reference_Step)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Reference_Solve_r05)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Reference_Step_r05)->Iterations(1)->Unit(benchmark::kMillisecond);

// The same reference NLP in multiple-shooting form (states as variables, RK4 as equality
// constraints), solved by an Ipopt application with the planner's options: the measured
// reason for condensing. cold: from hover every time; warm: from the previous solution,
// primal and dual.
void run_reference_multiple_shooting(benchmark::State& st, bool cold) {
  const MpcSettings s = settings_from("");
  const PointListSource src(cylinder(1, 0, 0.1, 0, 3, 10, 10, 2 * 3.14), {});
  const State x0 = rest_at({0, 0, 1});
  std::vector<double> ms_cpu, iters, wall;
  double clearance = 0;
  for (auto _ : st) {
    MpcPlanner planner(s);
    PlanResult r;
    planner.plan(x0, {5, 0.1, 1}, s.speed_mps, src, r);  // the problem with its obstacle points
    Ipopt::SmartPtr<MultipleShootingMpcNlp> ms = new MultipleShootingMpcNlp(planner.nlp());
    auto app = IpoptApplicationFactory();
    auto opt = app->Options();
    opt->SetIntegerValue("print_level", 0);
    opt->SetStringValue("sb", "yes");
    opt->SetIntegerValue("max_iter", s.ipopt.max_iter);
    opt->SetNumericValue("tol", s.ipopt.tol);
    opt->SetNumericValue("acceptable_tol", s.ipopt.acceptable_tol);
    opt->SetStringValue("mu_strategy", s.ipopt.mu_strategy);
    // The multiple-shooting KKT system is sparse (630 x 630): MUMPS, not the dense solver.
    opt->SetStringValue("linear_solver", "mumps");
    opt->SetIntegerValue("mumps_mem_percent", s.ipopt.mumps_mem_percent);
    opt->SetIntegerValue("mumps_pivot_order", s.ipopt.mumps_pivot_order);
    opt->SetIntegerValue("mumps_scaling", s.ipopt.mumps_scaling);
    opt->SetIntegerValue("mumps_permuting_scaling", s.ipopt.mumps_permuting_scaling);
    opt->SetIntegerValue("min_refinement_steps", s.ipopt.min_refinement_steps);
    opt->SetNumericValue("warm_start_bound_push", s.ipopt.warm_start_bound_push);
    opt->SetNumericValue("warm_start_mult_bound_push", s.ipopt.warm_start_mult_bound_push);
    opt->SetStringValue("jac_c_constant", "yes");
    app->Initialize();
    std::vector<double> hover(planner.nlp().num_variables(), 0.0);
    for (int j = 0; j < planner.nlp().horizon(); ++j) hover[2 * planner.nlp().horizon() + j] = 9.81;
    ms->from_inputs(hover.data(), ms->start().data());
    app->OptimizeTNLP(ms);
    for (int i = 0; i < 300; ++i) {
      if (cold) {
        ms->from_inputs(hover.data(), ms->start().data());
        opt->SetStringValue("warm_start_init_point", "no");
        opt->SetNumericValue("mu_init", 0.1);
      } else {
        ms->start() = ms->result();
        opt->SetStringValue("warm_start_init_point", "yes");
        opt->SetNumericValue("mu_init", s.ipopt.mu_init);
      }
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = thread_cpu_ms();
      app->ReOptimizeTNLP(ms);
      const double c = thread_cpu_ms() - c0;
      const double t =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      if (i >= 100) {
        ms_cpu.push_back(c);
        wall.push_back(t);
        iters.push_back(app->Statistics()->IterationCount());
      }
    }
    clearance = 1e9;
    for (int k = 1; k <= planner.nlp().horizon(); ++k) {
      const Eigen::Vector3d p(ms->result()[ms->s_index(0, k)], ms->result()[ms->s_index(1, k)],
                              ms->result()[ms->s_index(2, k)]);
      clearance = std::min(clearance, src.nearest_distance(p));
    }
  }
  report(st, ms_cpu, iters, wall);
  st.counters["clearance_m"] = clearance;
}
void BM_Reference_MultipleShooting_Cold(benchmark::State& st) {
  run_reference_multiple_shooting(st, true);
}
void BM_Reference_MultipleShooting_Warm(benchmark::State& st) {
  run_reference_multiple_shooting(st, false);
}
BENCHMARK(BM_Reference_MultipleShooting_Cold)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Reference_MultipleShooting_Warm)->Iterations(1)->Unit(benchmark::kMillisecond);

// A pillar field (seeded), flown in closed loop with the planner's own model.
void BM_Forest(benchmark::State& st) {
  const int m = static_cast<int>(st.range(0));
  const bool edge = st.range(1) != 0;
  MpcSettings s = settings_from(st.range(2) ? "" : "ipopt: {warm_start_duals: false}");
  s.nearest_count = m;
  s.edge_adjustment = edge;
  std::mt19937 rng(5);
  // The paper's density, 1/25 trees per m^2: one per 5 m x 5 m cell, jittered.
  std::uniform_real_distribution<double> jitter(-1.5, 1.5);
  std::vector<Eigen::Vector3d> obstacles, edges;
  for (double x = 4; x < 30; x += 5)
    for (double y = -10; y <= 10; y += 5) {
      const double cx = x + jitter(rng), cy = y + jitter(rng);
      for (const auto& p : cylinder(cx, cy, 0.2, 0, 3, 12, 17, 2 * M_PI)) obstacles.push_back(p);
      for (const auto& p : cylinder(cx, cy, 0.7, 0, 3, 12, 17, 2 * M_PI)) edges.push_back(p);
    }
  models::ObstacleMap map;
  map.build_from_points(obstacles, edges);
  const MapSource src(&map);
  std::vector<double> ms, iters, wall;
  double min_clear = 1e9;
  int fallbacks = 0;
  for (auto _ : st) {
    MpcPlanner planner(s);
    State x = rest_at({0, 0.3, 1});
    PlanResult r;
    for (int i = 0; i < 300; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = thread_cpu_ms();
      planner.plan(x, {32, 0.3, 1}, 3.0, src, r);
      ms.push_back(thread_cpu_ms() - c0);
      wall.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      iters.push_back(r.iterations);
      fallbacks += r.fallback != msg::MpcFallback::kNone;
      x = models::rk4_step(x, r.command, s.dt_s, s.rk4_substeps, s.model);
      min_clear = std::min(min_clear, src.nearest_distance(x.segment<3>(models::kPx)));
    }
    st.counters["final_x_m"] = x(models::kPx);
  }
  report(st, ms, iters, wall);
  st.counters["min_clearance_m"] = min_clear;
  st.counters["fallbacks"] = fallbacks;
}
BENCHMARK(BM_Forest)
    ->ArgsProduct({{1, 3, 5}, {1, 0}, {1}})
    ->Args({3, 1, 0})  // primal-only warm start (the reference's way), for comparison
    ->ArgNames({"M", "edge", "duals"})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// A wall across at x = 6 with a 1.6 m window centred (y 0.6, z 1.5) (world 0), or a beam
// across at x = 6, z 0.8..1.2 (world 1); points every 0.1 m; flown from (0, 0, 1) toward
// (30, 0, 1) at 5 m/s with the plugin's step: the escape's update, then plan() toward its
// target when it runs (detour off, the phase's escape speed, camera on the goal).
void BM_HardStep(benchmark::State& st) {
  const bool beam = st.range(0) != 0;
  const MpcSettings s = settings_from("");
  std::vector<Eigen::Vector3d> obstacles;
  for (double y = -10; y <= 10 + 1e-9; y += 0.1)
    for (double z = 0; z <= 6 + 1e-9; z += 0.1) {
      const bool in_window = std::abs(y - 0.6) < 0.8 && std::abs(z - 1.5) < 0.8;
      if (beam ? (z >= 0.8 - 1e-9 && z <= 1.2 + 1e-9) : !in_window) obstacles.emplace_back(6, y, z);
    }
  models::ObstacleMap map;
  map.build_from_points(obstacles, {});
  const MapSource src(&map);
  const EscapeSettings es = load_escape_settings(mpc_default_params());
  std::vector<double> ms, special_ms, iters, wall, escape_ms, solve_ms;
  double min_clear = 1e9, final_x = 0;
  int fallbacks = 0, special = 0, attempts = 0;
  for (auto _ : st) {
    MpcPlanner planner(s);
    StuckEscape escape(es);
    planner.set_altitude_limits(es.altitude_min_m, es.altitude_max_m);
    State x = rest_at({0, 0, 1});
    const Eigen::Vector3d goal(30, 0, 1);
    PlanResult r;
    for (int i = 0; i < 900; ++i) {  // 30 s
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = thread_cpu_ms();
      bool started = false;
      const Eigen::Vector3d p = x.segment<3>(models::kPx);
      escape.observe_yaw(x(models::kYaw));
      const EscapePhase phase = escape.update(i * s.dt_s, p, goal, src, &started);
      escape_ms.push_back(thread_cpu_ms() - c0);
      const bool escaping = phase == EscapePhase::kBackOff || phase == EscapePhase::kAttempt;
      if (phase == EscapePhase::kNoPassage) break;
      planner.set_detour(!escaping);  // as the plugin's escape step does
      planner.set_repulsion_radius(phase == EscapePhase::kAttempt ? es.repulsion_radius_m : -1.0);
      if (escaping)
        planner.set_look_at(escape.look_at(goal));
      else
        planner.clear_look_at();
      planner.plan(x, escaping ? escape.target() : goal, escaping ? escape.speed_mps() : 5.0, src,
                   r);
      const double c = thread_cpu_ms() - c0;
      ms.push_back(c);
      if (escaping || planner.detour_pitch_rad() != 0) {
        special_ms.push_back(c);
        ++special;
      }
      wall.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      iters.push_back(r.iterations);
      solve_ms.push_back(1e3 * r.solve_s);
      fallbacks += r.fallback != msg::MpcFallback::kNone;
      x = models::rk4_step(x, r.command, s.dt_s, s.rk4_substeps, s.model);
      min_clear = std::min(min_clear, src.nearest_distance(x.segment<3>(models::kPx)));
      if (x(models::kPx) > 12) break;  // through
    }
    final_x = x(models::kPx);
    attempts = escape.total_attempts();
  }
  report(st, ms, iters, wall);
  st.counters["final_x_m"] = final_x;
  st.counters["min_clearance_m"] = min_clear;
  st.counters["fallbacks"] = fallbacks;
  st.counters["special_steps"] = special;  // escaping, or climbing/descending (3-D detour)
  st.counters["escape_attempts"] = attempts;
  st.counters["escape_update_p99_ms"] = percentile(escape_ms, 0.99);  // CPU, in the step
  st.counters["ipopt_wall_p99_ms"] = percentile(solve_ms, 0.99);      // wall, in the step
  st.counters["iter_p99"] = percentile(iters, 0.99);
  if (!special_ms.empty()) {
    st.counters["special_median_ms"] = percentile(special_ms, 0.5);
    st.counters["special_p99_ms"] = percentile(special_ms, 0.99);
  }
}
BENCHMARK(BM_HardStep)
    ->Arg(0)
    ->Arg(1)
    ->ArgName("beam")
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
