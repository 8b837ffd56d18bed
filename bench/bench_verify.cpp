// Collision verification throughput and per-sample cost (docs/verify.md).
//
// The world: 200 vertical cylinders (radius 0.15..0.35 m, 6 m tall) placed uniformly at
// random in 40 x 40 m (seed 1), none closer than 0.35 m + radius to the flight lanes.
// The path: a lawn-mower flight at 1.5 m height through the forest, lanes 2 m apart along
// x, at 7 m/s sampled at 500 Hz (1.4 cm per sample), repeated as long as needed.
//
//   cmake -S . -B build -DKESTREL_BENCHMARKS=ON && cmake --build build --target bench_verify
//   build/bench/bench_verify --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <vector>

#include "models/collision/clearance_sweep.hpp"
#include "models/collision/collision_world.hpp"
#include "models/collision/path_verification.hpp"

namespace km = kestrel::models;
using Eigen::Vector3d;

namespace {

constexpr double kHalf_m = 20.0;  // 40 x 40 m
constexpr double kLane_m = 2.0;
constexpr double kRadius_m = 0.1;

double lane_y(int i) { return -kHalf_m + 1.0 + kLane_m * i; }  // 20 lanes, y = -19 .. 19

km::Scene forest200() {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> xy(-kHalf_m, kHalf_m), radius(0.15, 0.35);
  km::Scene scene;
  scene.ground_plane = true;
  while (scene.obstacles.size() < 200) {
    km::Cylinder tree;
    tree.center = {xy(rng), xy(rng), 3.0};
    tree.radius_m = radius(rng);
    tree.height_m = 6.0;
    double to_lane = 1e9;
    for (int i = 0; i < 20; ++i) to_lane = std::min(to_lane, std::abs(tree.center.y() - lane_y(i)));
    if (to_lane < tree.radius_m + 0.35) continue;
    km::Obstacle o;
    o.shape = tree;
    scene.obstacles.push_back(o);
  }
  return scene;
}

// The lawn-mower path: along each lane across the forest, a half circle outside it to the
// next; then the same pass backwards, and so on (continuous, never inside the forest's
// trees).
std::vector<Vector3d> lawnmower(std::size_t samples) {
  const double step = 7.0 / 500.0;
  std::vector<Vector3d> pass;
  for (int i = 0; i < 20; ++i) {
    const bool forward = i % 2 == 0;
    const double y = lane_y(i);
    for (double s = 0; s < 2 * kHalf_m + 2; s += step)
      pass.emplace_back(forward ? -kHalf_m - 1 + s : kHalf_m + 1 - s, y, 1.5);
    if (i == 19) break;
    const double x_end = forward ? kHalf_m + 1 : -kHalf_m - 1;
    const double r = 0.5 * kLane_m;
    for (double a = 0; a < M_PI; a += step / r)
      pass.emplace_back(x_end + (forward ? 1 : -1) * r * std::sin(a), y + r - r * std::cos(a), 1.5);
  }
  std::vector<Vector3d> path;
  path.reserve(samples);
  for (int n = 0; path.size() < samples; ++n)
    for (std::size_t k = 0; k < pass.size() && path.size() < samples; ++k)
      path.push_back(n % 2 == 0 ? pass[k] : pass[pass.size() - 1 - k]);
  return path;
}

struct Fixture {
  km::Scene scene = forest200();
  km::CollisionWorld world{scene};
  std::vector<Vector3d> path = lawnmower(1'000'000);
  std::vector<std::int64_t> t_ns;
  Fixture() {
    for (std::size_t i = 0; i < path.size(); ++i)
      t_ns.push_back(static_cast<std::int64_t>(i) * 2'000'000);
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

}  // namespace

// The whole `kestrel verify` computation on 1 million samples (contacts, minimum, nearest 5).
static void BM_VerifyPath_Forest200_1M(benchmark::State& state) {
  Fixture& f = fixture();
  std::int64_t queries = 0;
  for (auto _ : state) {
    const km::PathVerification r = km::verify_path(f.world, f.t_ns, f.path, kRadius_m, 5);
    benchmark::DoNotOptimize(r.minimum.distance_m);
    queries = r.fcl_queries;
    if (!r.clean()) state.SkipWithError("the bench path must be clean");
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(f.path.size()));
  state.counters["fcl_queries_per_sample"] =
      static_cast<double>(queries) / static_cast<double>(f.path.size());
}
BENCHMARK(BM_VerifyPath_Forest200_1M)->Unit(benchmark::kMillisecond)->Iterations(1);

// One sample at a time, timed one by one: the collision monitor's cost per plant state
// (closest_count 1, as the monitor runs it) with its median / p99 / max.
static void BM_SweepPerSample_Forest200(benchmark::State& state) {
  Fixture& f = fixture();
  km::ClearanceSweep sweep(f.world, kRadius_m, static_cast<int>(state.range(0)));
  std::vector<double> ns;
  ns.reserve(f.path.size());
  std::size_t k = 0;
  std::int64_t queries = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const km::SweepStep step = sweep.add_sample(f.path[k]);
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(step.contact);
    if (ns.size() < ns.capacity())
      ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
    if (++k == f.path.size()) {
      k = 0;
      queries += sweep.queries();
      sweep.reset();
    }
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["median_ns"] = percentile(ns, 0.5);
  state.counters["p99_ns"] = percentile(ns, 0.99);
  state.counters["max_ns"] = percentile(ns, 1.0);
  state.counters["fcl_queries_per_sample"] =
      static_cast<double>(queries + sweep.queries()) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_SweepPerSample_Forest200)->Arg(1)->Arg(5)->Iterations(1'000'000);

// For comparison: the plain approach, one broadphase (DynamicAABBTree) distance query of
// the swept capsule against the whole scene per sample.
static void BM_BroadphasePerSample_Forest200(benchmark::State& state) {
  Fixture& f = fixture();
  std::size_t k = 1;
  for (auto _ : state) {
    const km::SweptDistance d =
        f.world.swept_distance_to_scene(f.path[k - 1], f.path[k], kRadius_m);
    benchmark::DoNotOptimize(d.distance_m);
    if (++k == f.path.size()) k = 1;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_BroadphasePerSample_Forest200);

// One exact FCL query: swept capsule against one cylinder.
static void BM_FclCapsuleCylinder(benchmark::State& state) {
  Fixture& f = fixture();
  std::size_t k = 1;
  for (auto _ : state) {
    const km::SweptDistance d = f.world.swept_distance(0, f.path[k - 1], f.path[k], kRadius_m);
    benchmark::DoNotOptimize(d.distance_m);
    if (++k == f.path.size()) k = 1;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_FclCapsuleCylinder);

BENCHMARK_MAIN();
