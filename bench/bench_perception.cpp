// Perception timing (docs/perception.md): one 640x480 frame -> Obstacle + Edge KD-trees
// (with the keyframe step), and 30 waypoints x 3 nearest obstacle points, on the current
// frame only and with 100 keyframes; synthetic forest frames and the real sequences (TUM
// fr1_rpy, fr3_cabinet, 7-Scenes from KESTREL_DATA_DIR, at their recorded poses).
// Each benchmark times every iteration and reports median_us and p99_us counters; the
// frame benchmarks also count heap allocations per frame (malloc interposed below).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include "../tests/plugins/perception_real_data.hpp"
#include "../tests/plugins/perception_synthetic.hpp"
#include "models/obstacle_map/obstacle_map.hpp"
#include "plugins/perception/depth_processor.hpp"

// Per-iteration samples use CLOCK_THREAD_CPUTIME_ID, or CLOCK_MONOTONIC when built with
// -DKESTREL_BENCH_WALL_CLOCK.
#ifdef KESTREL_BENCH_WALL_CLOCK
constexpr clockid_t kClock = CLOCK_MONOTONIC;
#else
constexpr clockid_t kClock = CLOCK_THREAD_CPUTIME_ID;
#endif

// ---- allocation counter (glibc): counts malloc/calloc/realloc/memalign while enabled ----
extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);
extern "C" void* __libc_memalign(std::size_t, std::size_t);
namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
inline void count() {
  if (g_counting.load(std::memory_order_relaxed))
    g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace
extern "C" void* malloc(std::size_t n) noexcept {
  count();
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t n, std::size_t m) noexcept {
  count();
  return __libc_calloc(n, m);
}
extern "C" void* realloc(void* p, std::size_t n) noexcept {
  count();
  return __libc_realloc(p, n);
}
extern "C" int posix_memalign(void** p, std::size_t alignment, std::size_t n) noexcept {
  count();
  *p = __libc_memalign(alignment, n);
  return *p ? 0 : ENOMEM;
}

namespace {

using namespace kestrel;

// Thread CPU time: on this shared 2-core machine wall time mostly measures the other
// engineers' builds; CPU time measures our work (docs quote both where they differ).
inline std::chrono::time_point<std::chrono::steady_clock, std::chrono::nanoseconds> thread_now() {
  timespec ts;
  clock_gettime(kClock, &ts);
  return std::chrono::time_point<std::chrono::steady_clock, std::chrono::nanoseconds>(
      std::chrono::nanoseconds(static_cast<long long>(ts.tv_sec) * 1000000000LL + ts.tv_nsec));
}
using Eigen::Vector3d;
using perception::body_from_camera;
using perception::DepthProcessor;
using perception::PerceptionConfig;
// The camera of the synthetic frames (the paper's, looking along body +x); the real
// sequences carry their own intrinsics (FrameInput::camera) with the same mount.
const msg::CameraIntrinsics kCamera = perception::synthetic::paper_camera();
const msg::CameraMount kMount = perception::synthetic::forward_mount();

PerceptionConfig default_config() {
  return PerceptionConfig::from_params(PerceptionConfig::default_params());
}

void report_samples(benchmark::State& state, std::vector<double>& samples_us) {
  if (samples_us.empty()) return;
  std::sort(samples_us.begin(), samples_us.end());
  state.counters["median_us"] = samples_us[samples_us.size() / 2];
  state.counters["p99_us"] =
      samples_us[std::min(samples_us.size() - 1, samples_us.size() * 99 / 100)];
}

struct FrameInput {
  msg::DepthImage image;
  Vector3d position;
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  msg::CameraIntrinsics camera = perception::synthetic::paper_camera();  // the frame's camera
};

// 30 forest frames, the camera flying forward 0.2 m per frame (6 m/s at 30 Hz).
std::vector<FrameInput> forest_frames() {
  std::vector<FrameInput> frames;
  const auto scene = perception::synthetic::forest(1);
  for (int k = 0; k < 30; ++k) {
    const Vector3d position(0.2 * k, 0, 0);
    const auto depth = perception::synthetic::render(
        scene, kCamera, perception::synthetic::camera_at(kMount, position));
    frames.push_back(
        {perception::synthetic::to_f32_image(depth, kCamera.width_px, kCamera.height_px),
         position});
  }
  return frames;
}

// A real depth sequence (tests/plugins/perception_real_data.hpp: u16 frames with their
// intrinsics), each frame at its recorded camera pose, or all at the identity pose when
// `at_identity` (fr1_rpy's camera rotates through the sequence, so then nearly every frame
// differs from the last keyframe: the keyframe step's worst case). `name` is a Dataset::name
// of real_data::load_all() ("tum_fr1_rpy", "tum_fr3_cabinet", "7scenes"). Empty when the
// data is absent.
std::vector<FrameInput> real_frames(PerceptionConfig* c, const std::string& name,
                                    bool at_identity = false) {
  namespace rd = perception::real_data;
  std::vector<FrameInput> frames;
  rd::Dataset dataset;
  for (auto& d : rd::load_all())
    if (d.name == name) dataset = std::move(d);
  if (dataset.frames.empty()) return frames;
  *c = rd::config_for(dataset);
  for (const auto& f : dataset.frames) {
    FrameInput in;
    in.image = rd::read_png(f.path, dataset.scale_m);
    in.camera = rd::camera_of(dataset);
    if (in.image.bytes.empty()) continue;
    if (at_identity) {
      in.position = Vector3d::Zero();
    } else {
      rd::body_pose(f.world_from_camera, &in.position, &in.orientation);
    }
    frames.push_back(std::move(in));
  }
  return frames;
}

// Arg 0: the forest frames; 1: TUM fr1_rpy at its recorded poses (empty, and the
// benchmark marked skipped, when the data is absent).
std::vector<FrameInput> forest_or_tum_frames(benchmark::State& state, PerceptionConfig* c) {
  auto frames = state.range(0) == 0 ? forest_frames() : real_frames(c, "tum_fr1_rpy");
  if (frames.empty()) state.SkipWithError("no real data");
  return frames;
}

// Frame -> both trees: DepthProcessor::process + ObstacleMapBuilder::build (keyframe step
// included). Arg 0: synthetic forest (f32); 1: TUM fr1_rpy (u16) at its recorded poses;
// 2: the forest with keyframes_enabled = false (single-frame ablation: no keyframe step);
// 3: TUM fr1_rpy with every frame at the identity pose (nearly every frame a keyframe);
// 4: TUM fr3_cabinet; 5: 7-Scenes (u16 mm), both at their recorded poses.
void BM_FrameToTrees(benchmark::State& state) {
  PerceptionConfig c = default_config();
  std::vector<FrameInput> frames;
  switch (state.range(0)) {
    case 0: frames = forest_frames(); break;
    case 1: frames = real_frames(&c, "tum_fr1_rpy"); break;
    case 2:
      c.keyframes.enabled = false;
      frames = forest_frames();
      break;
    case 3: frames = real_frames(&c, "tum_fr1_rpy", true); break;
    case 4: frames = real_frames(&c, "tum_fr3_cabinet"); break;
    default: frames = real_frames(&c, "7scenes"); break;
  }
  if (frames.empty()) {
    state.SkipWithError("no real data");
    return;
  }
  DepthProcessor processor(c);
  models::ObstacleMapBuilder builder(c.keyframes, 64 * 48, 64 * 48, 6,
                                     static_cast<std::size_t>(c.kd_tree_leaf_size));
  std::vector<double> samples;
  samples.reserve(1 << 20);
  long allocations = 0, frames_done = 0;
  std::size_t k = 0, points = 0, edges = 0;
  for (auto _ : state) {
    const FrameInput& f = frames[k++ % frames.size()];
    g_counting = true;
    const long before = g_allocations.load();
    const auto t0 = thread_now();
    processor.process(f.image, f.camera, kMount, f.position, f.orientation);
    auto map = builder.build(processor.frame_cloud());
    const auto t1 = thread_now();
    allocations += g_allocations.load() - before;
    g_counting = false;
    ++frames_done;
    points += map->current_frame().cloud.size();
    edges += map->edge_point_count();
    benchmark::DoNotOptimize(map);
    samples.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
  }
  report_samples(state, samples);
  state.counters["allocs_per_frame"] = static_cast<double>(allocations) / std::max(1L, frames_done);
  state.counters["points"] = static_cast<double>(points) / std::max(1L, frames_done);
  state.counters["edge_points"] = static_cast<double>(edges) / std::max(1L, frames_done);
  state.counters["keyframes_created"] = static_cast<double>(builder.stats().keyframes_created);
  state.counters["pruned_shared"] = static_cast<double>(builder.stats().keyframes_pruned_shared);
  state.counters["pruned_points_per_frame"] =
      static_cast<double>(builder.stats().keyframe_points_pruned) / std::max(1L, frames_done);
}
BENCHMARK(BM_FrameToTrees)->DenseRange(0, 5)->Unit(benchmark::kMicrosecond)->MinTime(2.0);

// The build alone (both KD-trees + keyframe step). Arg 0: forest frames; 1: TUM fr1_rpy.
void BM_BuildOnly(benchmark::State& state) {
  PerceptionConfig c = default_config();
  const auto frames = forest_or_tum_frames(state, &c);
  if (frames.empty()) return;
  DepthProcessor processor(c);
  models::ObstacleMapBuilder builder(c.keyframes, 64 * 48, 64 * 48, 6,
                                     static_cast<std::size_t>(c.kd_tree_leaf_size));
  std::vector<double> samples;
  samples.reserve(1 << 20);
  std::size_t k = 0, index_bytes = 0;
  for (auto _ : state) {
    const FrameInput& f = frames[k++ % frames.size()];
    processor.process(f.image, f.camera, kMount, f.position, f.orientation);
    const auto t0 = thread_now();
    auto map = builder.build(processor.frame_cloud());
    const auto t1 = thread_now();
    index_bytes = map->current_frame().cloud.index_memory_bytes();
    benchmark::DoNotOptimize(map);
    samples.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
  }
  report_samples(state, samples);
  state.counters["obstacle_index_bytes"] = static_cast<double>(index_bytes);
}
BENCHMARK(BM_BuildOnly)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->MinTime(1.0);

// The current frame's Obstacle KD-tree alone (PointCloudTree::build over the processed
// frame's points, nanoflann's divideTree). Arg 0: forest frames; 1: TUM fr1_rpy.
void BM_ObstacleTreeBuild(benchmark::State& state) {
  PerceptionConfig c = default_config();
  const auto frames = forest_or_tum_frames(state, &c);
  if (frames.empty()) return;
  DepthProcessor processor(c);
  std::vector<std::vector<Eigen::Vector3f>> clouds;
  for (const auto& f : frames) {
    processor.process(f.image, f.camera, kMount, f.position, f.orientation);
    clouds.emplace_back(processor.obstacle_points(),
                        processor.obstacle_points() + processor.obstacle_count());
  }
  models::PointCloudTree tree;
  tree.reserve(64 * 48);
  std::vector<double> samples;
  samples.reserve(1 << 20);
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& cloud = clouds[k++ % clouds.size()];
    tree.clear();
    tree.append(cloud.data(), cloud.size());
    const auto t0 = thread_now();
    tree.build();
    const auto t1 = thread_now();
    benchmark::DoNotOptimize(tree.index_memory_bytes());
    samples.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
  }
  report_samples(state, samples);
}
BENCHMARK(BM_ObstacleTreeBuild)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->MinTime(1.0);

// DepthProcessor::process alone. Arg 0: forest frames (f32); 1: TUM fr1_rpy (u16).
void BM_ProcessOnly(benchmark::State& state) {
  PerceptionConfig c = default_config();
  const auto frames = forest_or_tum_frames(state, &c);
  if (frames.empty()) return;
  DepthProcessor processor(c);
  std::vector<double> samples;
  samples.reserve(1 << 20);
  std::size_t k = 0;
  for (auto _ : state) {
    const FrameInput& f = frames[k++ % frames.size()];
    const auto t0 = thread_now();
    processor.process(f.image, f.camera, kMount, f.position, f.orientation);
    const auto t1 = thread_now();
    benchmark::DoNotOptimize(processor.obstacle_count());
    samples.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
  }
  report_samples(state, samples);
}
BENCHMARK(BM_ProcessOnly)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->MinTime(1.0);

// 30 waypoints x 3 nearest obstacle points. Arg 0: the current frame only (waypoints
// straight ahead, inside the view). Arg 1: 100 keyframes (the camera turned on the spot
// through 100 headings, none wholly behind it) and a path that leaves the view
// (forward, then a 90-degree turn), so keyframes are searched.
void BM_Query30x3(benchmark::State& state) {
  PerceptionConfig c = default_config();
  c.keyframes.th_count = 1;  // every distinct heading becomes a keyframe
  DepthProcessor processor(c);
  models::ObstacleMapBuilder builder(c.keyframes, 64 * 48, 64 * 48, 6,
                                     static_cast<std::size_t>(c.kd_tree_leaf_size));
  const auto scene = perception::synthetic::forest(2);
  Handle<models::ObstacleMap> map;
  std::vector<Vector3d> waypoints;
  if (state.range(0) == 0) {
    const auto depth = perception::synthetic::render(
        scene, kCamera, perception::synthetic::camera_at(kMount, Vector3d::Zero()));
    processor.process(perception::synthetic::to_f32_image(depth, 640, 480), kCamera, kMount,
                      Vector3d::Zero(), Eigen::Quaterniond::Identity());
    map = builder.build(processor.frame_cloud());
    for (int i = 0; i < 30; ++i) waypoints.emplace_back(0.2 * (i + 1), 0.02 * i, 0.0);
  } else {
    // 101 headings from -100 to 0 degrees (1 degree apart; the last, looking along +x, is the
    // current frame): every frame differs, so the map ends with max_keyframes = 100.
    for (int k = 0; k <= 100; ++k) {
      const double yaw = (k - 100) * (M_PI / 180.0);
      const Eigen::Quaterniond q(Eigen::AngleAxisd(yaw, Vector3d::UnitZ()));
      Eigen::Isometry3d world_from_body = Eigen::Isometry3d::Identity();
      world_from_body.linear() = q.toRotationMatrix();
      const auto depth =
          perception::synthetic::render(scene, kCamera, world_from_body * body_from_camera(kMount));
      processor.process(perception::synthetic::to_f32_image(depth, 640, 480), kCamera, kMount,
                        Vector3d::Zero(), q);
      map = builder.build(processor.frame_cloud());
    }
    for (int i = 0; i < 15; ++i) waypoints.emplace_back(0.2 * (i + 1), 0.0, 0.0);
    for (int i = 0; i < 15; ++i)
      waypoints.emplace_back(3.0, 0.2 * (i + 1), 0.0);  // turns left, out of view
  }
  state.counters["keyframes"] = static_cast<double>(map->keyframe_count());
  state.counters["points"] = static_cast<double>(map->obstacle_point_count());
  std::vector<double> samples;
  samples.reserve(1 << 22);
  Vector3d points[3];
  double distances[3];
  for (auto _ : state) {
    const auto t0 = thread_now();
    for (const auto& w : waypoints) {
      map->nearest_obstacles(w, 3, points, distances);
      benchmark::DoNotOptimize(distances[0]);
    }
    const auto t1 = thread_now();
    samples.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
  }
  report_samples(state, samples);
}
BENCHMARK(BM_Query30x3)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->MinTime(1.0);

}  // namespace

BENCHMARK_MAIN();
