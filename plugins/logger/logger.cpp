#include "plugins/logger/logger.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <sstream>

#include "executive/base/json.hpp"
#include "models/obstacle_map/obstacle_map.hpp"

#ifdef KESTREL_LOGGER_HAS_SCENE
#include "models/scene/scene.hpp"
#endif

extern const char kestrel_logger_defaults_yaml[];

namespace kestrel::logger {

const char kTrajectoryHeader[] = "t_s,px,py,pz,qw,qx,qy,qz,vx,vy,vz,ax,ay,az";
const char kCommandsHeader[] =
    "t_s,ax,ay,az,yaw_rad,source,iterations,rounds,solve_ms,predicted_clearance_m,fallback,solver_"
    "status";
const char kHorizonsHeader[] = "t_s,k,px,py,pz,vx,vy,vz";

namespace {
const char* source_name(msg::CommandSource s) {
  switch (s) {
    case msg::CommandSource::kMpc: return "mpc";
    case msg::CommandSource::kBrake: return "brake";
    case msg::CommandSource::kHold: return "hold";
  }
  return "unknown";
}

std::FILE* open_csv(const std::string& dir, const char* name, const char* header) {
  const std::string path = dir + "/" + name;
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) throw ConfigError("logger: cannot write " + path);
  std::fprintf(f, "%s\n", header);
  std::fflush(f);
  return f;
}

// Copies `count` (<= size) of the cloud's points, evenly spaced: point k of the output is
// point floor(k * size / count) of the cloud.
void copy_decimated(const models::PointCloudTree& cloud, std::size_t count, Eigen::Vector3f* out) {
  const std::uint64_t total = cloud.size();  // k * total < 1e6 * 2^32: fits 64 bits
  for (std::size_t k = 0; k < count; ++k)
    out[k] = cloud.point(static_cast<std::size_t>(static_cast<std::uint64_t>(k) * total / count));
}

// Metres -> millimetres for depth.bin: 0 for no return (missing, free space, out of range).
std::uint16_t to_mm(double metres) {
  if (!(metres > 0) || !std::isfinite(metres)) return 0;
  const double mm = std::round(metres * 1000.0);
  return mm >= 1 && mm <= 65534 ? static_cast<std::uint16_t>(mm) : 0;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, i == 0 ? 0 : i - 1)];
}
}  // namespace

void FlightStats::add(const msg::VehicleState& s, const Eigen::Vector3d& forward_unit) {
  if (!s.position_m.allFinite() || !s.velocity_mps.allFinite()) return;
  if (samples > 0) distance_m += (s.position_m - last_position_m).norm();
  ++samples;
  const double forward = s.velocity_mps.dot(forward_unit);
  const double delta = forward - forward_mean_mps;
  forward_mean_mps += delta / static_cast<double>(samples);
  forward_m2 += delta * (forward - forward_mean_mps);
  max_speed_mps = std::max(max_speed_mps, s.velocity_mps.norm());
  last_position_m = s.position_m;
  last_t_s = to_seconds(s.t_ns);
}

double FlightStats::forward_std_mps() const {
  return samples > 1 ? std::sqrt(forward_m2 / static_cast<double>(samples - 1)) : 0.0;
}

Logger::~Logger() { stop(); }

void Logger::configure(PluginContext& ctx) {
  const Params defaults = Params::from_text(kestrel_logger_defaults_yaml,
                                            "plugins/logger/params/logger.yaml", ctx.task_name());
  const Params p =
      Params::overlay(Params::overlay_known(defaults, ctx.shared_params()), ctx.params());
  // Bounded before narrowing to int or sizing a ring (a huge value would overflow or
  // fail the allocation).
  const auto in_range = [&p](const char* key, std::int64_t lo, std::int64_t hi) {
    const std::int64_t v = p.get_int(key);
    if (v < lo || v > hi)
      p.fail(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "] (got " +
                      std::to_string(v) + ")");
    return v;
  };
  trajectory_every_n_ = static_cast<int>(in_range("trajectory_every_n", 1, 1'000'000));
  horizon_every_n_ = static_cast<int>(in_range("horizon_every_n", 1, 1'000'000));
  writer_period_ms_ = static_cast<int>(in_range("writer_period_ms", 1, 60'000));
  const auto capacity = [&](const char* key) {
    const std::int64_t n = in_range(key, 2, std::int64_t{1} << 24);
    return std::bit_ceil(static_cast<std::size_t>(n));  // SpscRing needs a power of two
  };
  trajectory_ring_ =
      std::make_unique<SpscRing<msg::VehicleState>>(capacity("trajectory_ring_capacity"));
  command_ring_ = std::make_unique<SpscRing<CommandRecord>>(capacity("command_ring_capacity"));
  horizon_ring_ =
      std::make_unique<SpscRing<msg::PredictedHorizon>>(capacity("horizon_ring_capacity"));
  solve_ms_.reserve(static_cast<std::size_t>(in_range("max_solve_time_samples", 0, 100'000'000)));

  points_every_n_ = static_cast<int>(in_range("points_every_n", 0, 1'000'000));
  points_max_obstacle_ = static_cast<std::size_t>(in_range("points_max_obstacle", 0, 1'000'000));
  points_max_edge_ = static_cast<std::size_t>(in_range("points_max_edge", 0, 1'000'000));
  const auto point_frames = static_cast<std::size_t>(in_range("points_ring_frames", 1, 4096));
  if (points_every_n_ > 0)
    point_slots_.init(point_frames, [this](PointSlot& s) {
      s.points.resize(points_max_obstacle_ + points_max_edge_);
    });
  depth_every_n_ = static_cast<int>(in_range("depth_every_n", 0, 1'000'000));
  depth_stride_px_ = static_cast<int>(in_range("depth_stride_px", 1, 64));
  depth_max_pixels_ = static_cast<std::size_t>(in_range("depth_max_pixels", 1, 16'777'216));
  const auto depth_frames = static_cast<std::size_t>(in_range("depth_ring_frames", 1, 256));
  if (depth_every_n_ > 0)
    depth_slots_.init(depth_frames, [this](DepthSlot& s) { s.depth_mm.resize(depth_max_pixels_); });

  forward_unit_ = p.get_vec3("forward_direction");
  const std::string scene_file = p.get_string("scene_file");
  if (!scene_file.empty()) {
#ifdef KESTREL_LOGGER_HAS_SCENE
    const models::Scene scene = models::load_scene(scene_file);
    forward_unit_ = scene.goal - scene.start;
#else
    // Built without models/scene: read only the start and goal points.
    const Params scene = Params::from_file(scene_file, ctx.task_name());
    forward_unit_ = scene.get_vec3("goal") - scene.get_vec3("start");
#endif
  }
  if (forward_unit_.norm() < 1e-9)
    p.fail("forward_direction", "must not be zero (or start == goal in the scene)");
  forward_unit_.normalize();

  true_state_ = &ctx.input<msg::VehicleState>("true_state", Wiring::kOptional);
  command_ = &ctx.input<msg::AccelerationCommand>("command", Wiring::kOptional);
  status_ = &ctx.input<msg::MpcStatus>("status", Wiring::kOptional);
  horizon_ = &ctx.input<msg::PredictedHorizon>("horizon", Wiring::kOptional);
  obstacles_ = &ctx.input<msg::ObstacleSnapshot>("obstacles", Wiring::kOptional);
  depth_ = &ctx.input<msg::DepthFrame>("depth", Wiring::kOptional);

  run_dir_ = ctx.run_dir();
  if (!ctx.run_dir().empty()) {
    trajectory_file_ = open_csv(ctx.run_dir(), "trajectory.csv", kTrajectoryHeader);
    commands_file_ = open_csv(ctx.run_dir(), "commands.csv", kCommandsHeader);
    horizons_file_ = open_csv(ctx.run_dir(), "horizons.csv", kHorizonsHeader);
  }
  writer_ = std::thread([this] { writer_loop(); });
}

void Logger::take_command(const msg::AccelerationCommand& c) {
  if (pending_count_ == static_cast<int>(pending_.size())) flush_pending(true);
  pending_waited_[static_cast<std::size_t>(pending_count_)] = false;
  CommandRecord& r = pending_[static_cast<std::size_t>(pending_count_++)];
  r.command = c;
  r.has_status = false;
}

void Logger::take_status(const msg::MpcStatus& s) {
  ++statuses_seen_;
  if (solve_ms_.size() < solve_ms_.capacity()) solve_ms_.push_back(to_seconds(s.solve_ns) * 1e3);
  const auto reason = static_cast<std::size_t>(s.fallback);
  ++fallbacks_[std::min(reason, fallbacks_.size() - 1)];
  if (status_count_ == static_cast<int>(statuses_.size())) {
    std::move(statuses_.begin() + 1, statuses_.end(), statuses_.begin());
    --status_count_;
  }
  statuses_[static_cast<std::size_t>(status_count_++)] = s;
}

// Joins each pending command with the status of the same time and hands it to the
// writer. A command without a status yet waits for the next job, unless `all`.
void Logger::flush_pending(bool all) {
  int kept = 0;
  for (int i = 0; i < pending_count_; ++i) {
    CommandRecord r = pending_[static_cast<std::size_t>(i)];
    for (int j = 0; j < status_count_; ++j) {
      if (statuses_[static_cast<std::size_t>(j)].t_ns == r.command.t_ns) {
        r.status = statuses_[static_cast<std::size_t>(j)];
        r.has_status = true;
        break;
      }
    }
    const bool waited = pending_waited_[static_cast<std::size_t>(i)];
    if (r.has_status || all || waited) {
      if (!command_ring_->try_push(r)) ++dropped_commands_;
    } else {
      pending_[static_cast<std::size_t>(kept)] = r;
      pending_waited_[static_cast<std::size_t>(kept++)] = true;
    }
  }
  pending_count_ = kept;
}

// The current frame's obstacle points (what this frame saw; the map's keyframes are earlier
// frames, in earlier records) and the map's edge points, each decimated to its bound, into a
// preallocated slot.
void Logger::take_obstacles(const msg::ObstacleSnapshot& snapshot) {
  if (!snapshot.map || points_every_n_ == 0 || maps_seen_++ % points_every_n_ != 0) return;
  std::uint32_t index = 0;
  PointSlot* slot = point_slots_.acquire(index);
  if (slot == nullptr) {
    ++dropped_point_frames_;
    return;
  }
  const models::ObstacleMap& map = *snapshot.map;
  const models::PointCloudTree& current = map.current_frame().cloud;
  const std::size_t total = current.size();
  const std::size_t obstacles = std::min(total, points_max_obstacle_);
  copy_decimated(current, obstacles, slot->points.data());
  const std::size_t edge_total = map.edges().size();
  const std::size_t edges = std::min(edge_total, points_max_edge_);
  copy_decimated(map.edges(), edges, slot->points.data() + obstacles);
  models::PointFrameHeader& h = slot->header;
  h.obstacle_count = static_cast<std::uint32_t>(obstacles);
  h.edge_count = static_cast<std::uint32_t>(edges);
  h.blind = map.blind();
  h.capture_ns = snapshot.capture_ns;
  h.frame_index = map.frame_index();
  h.obstacle_total = static_cast<std::uint32_t>(std::min<std::size_t>(total, UINT32_MAX));
  h.edge_total = static_cast<std::uint32_t>(std::min<std::size_t>(edge_total, UINT32_MAX));
  h.map_obstacle_total =
      static_cast<std::uint32_t>(std::min<std::size_t>(map.obstacle_point_count(), UINT32_MAX));
  h.keyframes = static_cast<std::uint32_t>(map.keyframe_count());
  point_slots_.publish(index);
}

// Every depth_stride_px-th pixel of every depth_stride_px-th row, in millimetres, with the
// intrinsics of that smaller image and the camera's pose, into a preallocated slot.
void Logger::take_depth(const msg::DepthFrame& frame) {
  if (!frame.image || depth_every_n_ == 0 || depth_seen_++ % depth_every_n_ != 0) return;
  const msg::DepthImage& image = *frame.image;
  const int s = depth_stride_px_;
  const int w = (image.width + s - 1) / s, h = (image.height + s - 1) / s;
  const bool f32 = image.encoding == msg::DepthEncoding::kF32;
  const std::size_t bytes_per_pixel = f32 ? 4 : 2;
  if (w <= 0 || h <= 0 ||
      image.bytes.size() < static_cast<std::size_t>(image.width) *
                               static_cast<std::size_t>(image.height) * bytes_per_pixel) {
    ++dropped_depth_frames_;
    return;
  }
  if (static_cast<std::size_t>(w) * static_cast<std::size_t>(h) > depth_max_pixels_) {
    ++depth_too_large_;
    return;
  }
  std::uint32_t index = 0;
  DepthSlot* slot = depth_slots_.acquire(index);
  if (slot == nullptr) {
    ++dropped_depth_frames_;
    return;
  }
  std::uint16_t* out = slot->depth_mm.data();
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const std::size_t at =
          static_cast<std::size_t>(v * s) * static_cast<std::size_t>(image.width) +
          static_cast<std::size_t>(u * s);
      if (f32) {
        *out++ = to_mm(image.f32()[at]);
      } else {
        const std::uint16_t raw = image.u16()[at];
        *out++ = raw == 0 || raw == 65535 ? 0 : to_mm(raw * image.scale_m);
      }
    }
  models::DepthFrameHeader& hd = slot->header;
  hd.width_px = static_cast<std::uint32_t>(w);
  hd.height_px = static_cast<std::uint32_t>(h);
  hd.stride_px = static_cast<std::uint32_t>(s);
  hd.capture_ns = frame.capture_ns;
  // Pixel (u', v') of the written image is (s u', s v') of the full one.
  hd.fx_px = frame.intrinsics.fx_px / s;
  hd.fy_px = frame.intrinsics.fy_px / s;
  hd.cx_px = frame.intrinsics.cx_px / s;
  hd.cy_px = frame.intrinsics.cy_px / s;
  hd.camera_position_m =
      frame.position_m + frame.orientation * frame.mount.translation_body_from_camera_m;
  hd.world_from_camera = Eigen::Quaterniond(frame.orientation.toRotationMatrix() *
                                            frame.mount.rotation_body_from_camera);
  depth_slots_.publish(index);
}

void Logger::step(const StepContext&) {
  msg::VehicleState s;
  while (true_state_->pop(s)) {
    stats_.add(s, forward_unit_);
    if (trajectory_seen_++ % trajectory_every_n_ == 0 && !trajectory_ring_->try_push(s))
      ++dropped_trajectory_;
  }
  msg::MpcStatus st;
  while (status_->pop(st)) take_status(st);
  msg::AccelerationCommand c;
  while (command_->pop(c)) take_command(c);
  flush_pending(false);
  msg::PredictedHorizon& h = step_horizon_;
  while (horizon_->pop(h)) {
    if (horizons_seen_++ % horizon_every_n_ == 0 && !horizon_ring_->try_push(h))
      ++dropped_horizons_;
  }
  {
    msg::ObstacleSnapshot snapshot;  // released at the end of this block
    while (obstacles_->pop(snapshot)) take_obstacles(snapshot);
  }
  {
    msg::DepthFrame frame;
    while (depth_->pop(frame)) take_depth(frame);
  }
}

namespace {
std::FILE* open_binary(const std::string& dir, const char* name, std::int64_t& errors) {
  if (dir.empty()) return nullptr;
  std::FILE* f = std::fopen((dir + "/" + name).c_str(), "wb");
  if (f == nullptr) ++errors;
  return f;
}
}  // namespace

void Logger::write_points(const PointSlot& slot) {
  if (points_file_ == nullptr) points_file_ = open_binary(run_dir_, "points.bin", file_errors_);
  if (points_file_ == nullptr) return;
  std::array<unsigned char, models::kPointFrameHeaderBytes> header{};
  models::encode_point_frame_header(slot.header, header);
  std::fwrite(header.data(), 1, header.size(), points_file_);
  const std::size_t n = std::size_t{slot.header.obstacle_count} + slot.header.edge_count;
  static_assert(sizeof(Eigen::Vector3f) == 12, "points are written as packed float32 x y z");
  std::fwrite(slot.points.data(), sizeof(Eigen::Vector3f), n, points_file_);
  ++point_frames_written_;
}

void Logger::write_depth(const DepthSlot& slot) {
  if (depth_file_ == nullptr) depth_file_ = open_binary(run_dir_, "depth.bin", file_errors_);
  if (depth_file_ == nullptr) return;
  std::array<unsigned char, models::kDepthFrameHeaderBytes> header{};
  models::encode_depth_frame_header(slot.header, header);
  std::fwrite(header.data(), 1, header.size(), depth_file_);
  std::fwrite(slot.depth_mm.data(), sizeof(std::uint16_t),
              std::size_t{slot.header.width_px} * slot.header.height_px, depth_file_);
  ++depth_frames_written_;
}

void Logger::drain_once() {
  msg::VehicleState s;
  while (trajectory_ring_->try_pop(s)) {
    if (trajectory_file_ == nullptr) continue;
    const auto& p = s.position_m;
    const auto& q = s.orientation;
    const auto& v = s.velocity_mps;
    const auto& a = s.thrust_accel_mps2;
    std::fprintf(trajectory_file_,
                 "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n",
                 to_seconds(s.t_ns), p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z(), v.x(), v.y(),
                 v.z(), a.x(), a.y(), a.z());
    ++rows_trajectory_;
  }
  CommandRecord r;
  while (command_ring_->try_pop(r)) {
    if (commands_file_ == nullptr) continue;
    const auto& a = r.command.accel_mps2;
    std::fprintf(commands_file_, "%.6f,%.9g,%.9g,%.9g,%.9g,%s,", to_seconds(r.command.t_ns), a.x(),
                 a.y(), a.z(), r.command.yaw_rad, source_name(r.command.source));
    if (r.has_status)
      std::fprintf(commands_file_, "%d,%d,%.6f,%.9g,%s,%d\n", r.status.iterations, r.status.rounds,
                   to_seconds(r.status.solve_ns) * 1e3, r.status.predicted_clearance_m,
                   msg::to_string(r.status.fallback), r.status.solver_status);
    else
      std::fprintf(commands_file_, ",,,,,\n");
    ++rows_commands_;
  }
  msg::PredictedHorizon& h = writer_horizon_;
  while (horizon_ring_->try_pop(h)) {
    if (horizons_file_ == nullptr) continue;
    const int steps = std::clamp(h.steps, 0, msg::kMaxHorizon);
    for (int k = 0; k <= steps; ++k) {
      const auto& p = h.position_m[static_cast<std::size_t>(k)];
      const auto& v = h.velocity_mps[static_cast<std::size_t>(k)];
      std::fprintf(horizons_file_, "%.6f,%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", to_seconds(h.t_ns), k,
                   p.x(), p.y(), p.z(), v.x(), v.y(), v.z());
    }
    ++rows_horizons_;
  }
  std::uint32_t index = 0;
  while (const PointSlot* slot = point_slots_.next_filled(index)) {
    write_points(*slot);
    point_slots_.release(index);
  }
  while (const DepthSlot* slot = depth_slots_.next_filled(index)) {
    write_depth(*slot);
    depth_slots_.release(index);
  }
}

void Logger::flush_files() {
  for (std::FILE* f : {trajectory_file_, commands_file_, horizons_file_, points_file_, depth_file_})
    if (f != nullptr) std::fflush(f);
}

void Logger::writer_loop() {
  while (!stopping_.load(std::memory_order_acquire)) {
    drain_once();
    flush_files();
    // Sleep in 1 ms slices so stop() never waits a whole long period.
    for (int ms = 0; ms < writer_period_ms_ && !stopping_.load(std::memory_order_acquire); ++ms)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

void Logger::stop() {
  if (stopped_ || !writer_.joinable()) return;
  stopped_ = true;
  // Commands still waiting for a status go out without one (the run ended).
  flush_pending(true);
  stopping_.store(true, std::memory_order_release);
  writer_.join();
  drain_once();  // after join: this thread is now the only consumer
  for (std::FILE** f :
       {&trajectory_file_, &commands_file_, &horizons_file_, &points_file_, &depth_file_}) {
    if (*f != nullptr) std::fclose(*f);
    *f = nullptr;
  }
}

void Logger::report(Report& report) const {
  report.add("samples", stats_.samples);
  report.add("distance_m", stats_.distance_m);
  report.add("forward_speed_mean_mps", stats_.forward_mean_mps);
  report.add("forward_speed_std_mps", stats_.forward_std_mps());
  report.add("max_speed_mps", stats_.max_speed_mps);
  report.add("last_t_s", stats_.last_t_s);
  std::ostringstream pos;
  pos.precision(9);
  pos << "[" << stats_.last_position_m.x() << ", " << stats_.last_position_m.y() << ", "
      << stats_.last_position_m.z() << "]";
  report.add_json("last_position_m", pos.str());
  report.add("mpc_statuses", statuses_seen_);
  report.add("solve_ms_median", percentile(solve_ms_, 0.5));
  report.add("solve_ms_p99", percentile(solve_ms_, 0.99));
  report.add("solve_ms_max",
             solve_ms_.empty() ? 0.0 : *std::max_element(solve_ms_.begin(), solve_ms_.end()));
  std::ostringstream fb;
  fb << "{";
  bool first = true;
  for (std::size_t i = 0; i < fallbacks_.size(); ++i) {
    if (fallbacks_[i] == 0 || i == static_cast<std::size_t>(msg::MpcFallback::kNone)) continue;
    fb << (first ? "" : ", ") << json::quote(msg::to_string(static_cast<msg::MpcFallback>(i)))
       << ": " << fallbacks_[i];
    first = false;
  }
  fb << "}";
  report.add_json("fallbacks", fb.str());
  std::int64_t fallback_total = 0;
  for (std::size_t i = 1; i < fallbacks_.size(); ++i) fallback_total += fallbacks_[i];
  report.add("fallback_count", fallback_total);
  report.add("rows_trajectory", rows_trajectory_);
  report.add("rows_commands", rows_commands_);
  report.add("rows_horizons", rows_horizons_);
  report.add("dropped_trajectory", static_cast<std::int64_t>(dropped_trajectory_));
  report.add("dropped_commands", static_cast<std::int64_t>(dropped_commands_));
  report.add("dropped_horizons", static_cast<std::int64_t>(dropped_horizons_));
  report.add("point_frames", point_frames_written_);
  report.add("depth_frames", depth_frames_written_);
  report.add("dropped_point_frames", static_cast<std::int64_t>(dropped_point_frames_));
  report.add("dropped_depth_frames", static_cast<std::int64_t>(dropped_depth_frames_));
  report.add("depth_frames_too_large", static_cast<std::int64_t>(depth_too_large_));
  report.add("file_errors", file_errors_);
  report.add(
      "dropped_in_channels",
      static_cast<std::int64_t>(true_state_->dropped() + command_->dropped() + status_->dropped() +
                                horizon_->dropped() + obstacles_->dropped() + depth_->dropped()));
}

KESTREL_REGISTER_PLUGIN("logger", Logger);
KESTREL_REGISTER_PLUGIN_DEFAULTS("logger", kestrel_logger_defaults_yaml,
                                 "plugins/logger/params/logger.yaml");

}  // namespace kestrel::logger
