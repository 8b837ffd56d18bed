// Camera timing (docs/camera.md): one depth frame of a 200-tree forest (vertical
// cylinders as 16-sided prisms) by Embree on one thread, 640 x 480 and 320 x 240, with
// and without the ground plane; the stereo noise pass; the whole plugin step.
// 640 x 480 with the ground also with each build of the ray loop (loop:0 baseline SSE2,
// 1 AVX2 — the N100's widest —, 2 AVX-512; counter ray_loop: the build actually used,
// the widest at or below the argument that this CPU has).
// The camera flies forward 0.2 m per frame (6 m/s at 30 Hz) over 30 poses. Each
// benchmark times every iteration and reports median_us and p99_us counters (thread CPU
// time; build with -DKESTREL_BENCH_WALL_CLOCK for wall time).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <ctime>
#include <filesystem>
#include <vector>

#include "executive/testing.hpp"
#include "models/scene/procedural.hpp"
#include "plugins/camera/camera_plugin.hpp"
#include "plugins/camera/depth_noise.hpp"
#include "plugins/camera/depth_renderer.hpp"

#ifdef KESTREL_BENCH_WALL_CLOCK
constexpr clockid_t kClock = CLOCK_MONOTONIC;
#else
constexpr clockid_t kClock = CLOCK_THREAD_CPUTIME_ID;
#endif

namespace {

using namespace kestrel;
using namespace kestrel::camera;

double now_us() {
  timespec ts;
  clock_gettime(kClock, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

void report_samples(benchmark::State& state, std::vector<double>& samples_us) {
  if (samples_us.empty()) return;
  std::sort(samples_us.begin(), samples_us.end());
  state.counters["median_us"] = samples_us[samples_us.size() / 2];
  state.counters["p99_us"] =
      samples_us[std::min(samples_us.size() - 1, samples_us.size() * 99 / 100)];
}

// A forest of exactly 200 trees (1/25 per m^2 over 110 m x 50 m, the first 200 kept),
// the course from (0, 0, 1.5) along +x: the camera looks down the forest's length.
models::Scene forest_200(bool ground) {
  models::ProceduralOptions o;
  o.kind = "forest";
  o.seed = 1;
  o.length_m = 100;
  o.width_m = 50;
  models::Scene s = models::generate_scene(o);
  if (s.obstacles.size() > 200) s.obstacles.resize(200);
  s.ground_plane = ground;
  return s;
}

Intrinsics intrinsics(int width) {
  Intrinsics k;
  const double scale = width / 640.0;
  k.width_px = width;
  k.height_px = width * 3 / 4;
  k.fx_px = k.fy_px = 320 * scale;
  k.cx_px = 320 * scale;
  k.cy_px = 240 * scale;
  return k;
}

void BM_Render(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0));
  const bool ground = state.range(1) != 0;
  const models::Scene scene = forest_200(ground);
  RenderOptions options;
  options.widest_ray_loop = static_cast<RayLoop>(state.range(2));
  const DepthRenderer renderer(scene, options);
  const Intrinsics k = intrinsics(width);
  std::vector<float> depth(static_cast<std::size_t>(k.width_px) *
                           static_cast<std::size_t>(k.height_px));
  const Eigen::Matrix3d R = Mount{}.R_body_camera;  // level, facing +x
  std::vector<double> samples;
  int frame = 0;
  for (auto _ : state) {
    const Eigen::Vector3d p(0.2 * (frame++ % 30), 0, 1.5);
    const double t0 = now_us();
    renderer.render(k, p, R, depth.data());
    samples.push_back(now_us() - t0);
    benchmark::DoNotOptimize(depth.data());
  }
  state.counters["trees"] = static_cast<double>(scene.obstacles.size());
  state.counters["triangles"] = static_cast<double>(renderer.triangle_count());
  state.counters["ray_loop"] = static_cast<double>(renderer.ray_loop());
  report_samples(state, samples);
}
BENCHMARK(BM_Render)
    ->ArgNames({"width", "ground", "loop"})
    ->Args({640, 0, 2})
    ->Args({640, 1, 2})
    ->Args({640, 1, 1})
    ->Args({640, 1, 0})
    ->Args({320, 0, 2})
    ->Args({320, 1, 2})
    ->Unit(benchmark::kMillisecond);

void BM_StereoNoise(benchmark::State& state) {
  const models::Scene scene = forest_200(true);
  const DepthRenderer renderer(scene, {});
  const Intrinsics k = intrinsics(640);
  std::vector<float> clean(640 * 480), depth(640 * 480);
  renderer.render(k, {0, 0, 1.5}, Mount{}.R_body_camera, clean.data());
  NoiseOptions o;
  o.model = NoiseModel::kStereo;
  DepthNoise noise(o, 640, 480, 1);
  std::vector<double> samples;
  for (auto _ : state) {
    depth = clean;
    const double t0 = now_us();
    noise.apply(depth.data());
    samples.push_back(now_us() - t0);
    benchmark::DoNotOptimize(depth.data());
  }
  report_samples(state, samples);
}
BENCHMARK(BM_StereoNoise)->Unit(benchmark::kMillisecond);

// The plugin's whole step (acquire a pool image, render with the ground, noise, publish).
void BM_CameraStep(benchmark::State& state) {
  const std::string noise = state.range(0) ? "stereo" : "none";
  const std::string file = (std::filesystem::temp_directory_path() /
                            ("kestrel_bench_camera_" + std::to_string(::getpid()) + ".yaml"))
                               .string();
  models::save_scene(forest_200(true), file);
  CameraPlugin plugin;
  PluginContext ctx("camera", Params(), 33'333'333, "",
                    Params::from_text("scene_file: " + file + "\nnoise: " + noise + "\n", "bench"));
  plugin.configure(ctx);
  std::filesystem::remove(file);
  kestrel::testing::Feed<msg::VehicleState> feed;
  ctx.find_input<msg::VehicleState>("state")->bind(&feed);
  auto* out = ctx.find_output<msg::DepthFrame>("depth");
  std::vector<double> samples;
  int frame = 0;
  for (auto _ : state) {
    msg::VehicleState s;
    s.position_m = {0.2 * (frame++ % 30), 0, 1.5};
    feed.push(s);
    out->clear_staged();  // the consumer lets go of the image
    const double t0 = now_us();
    plugin.step(kestrel::testing::step_at(0));
    samples.push_back(now_us() - t0);
  }
  report_samples(state, samples);
}
BENCHMARK(BM_CameraStep)->ArgNames({"stereo"})->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
