#include "plugins/mavlink/link_plugin.hpp"

#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <thread>

#include "executive/base/error.hpp"
#include "models/scene/scene.hpp"
#include "plugins/mavlink/frames.hpp"

extern const char kestrel_mavlink_yaml[];

namespace kestrel::mavlink {
namespace {

Params mavlink_defaults() {
  return Params::from_text(kestrel_mavlink_yaml, "plugins/mavlink/mavlink.yaml");
}

Nanoseconds ms(double v) { return static_cast<Nanoseconds>(v * 1e6); }

constexpr std::uint8_t kPx4CustomMainModeOffboard = 6;

const char* brake_message(BrakeReason r) {
  switch (r) {
    case BrakeReason::kNoLink: return "mavlink: holding: no HEARTBEAT from the autopilot yet";
    case BrakeReason::kLinkLost: return "mavlink: braking: the autopilot's HEARTBEAT stopped";
    case BrakeReason::kReboot: return "mavlink: braking: the autopilot rebooted";
    case BrakeReason::kNonFinite:
      return "mavlink: braking: NaN/inf in a received message (dropped)";
    case BrakeReason::kNoState: return "mavlink: holding: no vehicle state yet";
    case BrakeReason::kStaleState: return "mavlink: braking: the vehicle state is stale";
    case BrakeReason::kNoDepth: return "mavlink: braking: no depth frame within depth_timeout_ms";
    case BrakeReason::kNoCommand: return "mavlink: holding: no command from the MPC yet";
    case BrakeReason::kStaleCommand: return "mavlink: braking: the MPC's command is stale";
    case BrakeReason::kPlannerBrake: return "mavlink: braking: the MPC braked";
    case BrakeReason::kNone: break;
  }
  return "mavlink: ok";
}

}  // namespace

Nanoseconds monotonic_now() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<Nanoseconds>(ts.tv_sec) * kNanosecondsPerSecond + ts.tv_nsec;
}

MavlinkLinkPlugin::~MavlinkLinkPlugin() { stop(); }

void MavlinkLinkPlugin::configure(PluginContext& ctx) {
  const Params p = Params::overlay(mavlink_defaults(), ctx.params());
  const std::string mode = p.get_string("output_mode");
  if (mode == "position") {
    mode_ = OutputMode::kPosition;
  } else if (mode == "attitude") {
    mode_ = OutputMode::kAttitude;
  } else {
    throw ConfigError(p.where("output_mode") + ": must be position or attitude (got '" + mode +
                      "')");
  }
  safety_.state_timeout_ns = ms(p.get_positive("state_timeout_ms"));
  safety_.link_timeout_ns = ms(p.get_positive("link_timeout_ms"));
  safety_.command_timeout_ns = ms(p.get_positive("command_timeout_ms"));
  safety_.depth_timeout_ns = ms(p.get_positive("depth_timeout_ms"));
  safety_.reboot_hold_ns = ms(p.get_in_range("reboot_hold_ms", 0, 60'000));
  attitude_settings_.hover_thrust = p.get_in_range("hover_thrust", 0.01, 1.0);
  attitude_settings_.thrust_to_weight = p.get_in_range("thrust_to_weight", 1.0, 20.0);
  attitude_settings_.tilt_max_rad = p.get_in_range("tilt_max_rad", 0.05, 1.5);
  attitude_settings_.gravity_mps2 = p.get_positive("gravity_mps2");
  brake_kp_per_s_ = p.get_positive("brake_kp_per_s");
  lookahead_steps_ =
      static_cast<int>(p.get_in_range("horizon_lookahead_steps", 0, msg::kMaxHorizon));
  const auto id = [&](const char* key, double lo) {
    return static_cast<std::uint8_t>(p.get_in_range(key, lo, 255));
  };
  target_system_ = id("target_system", 0);
  target_component_ = id("target_component", 0);
  heartbeat_period_ns_ = static_cast<Nanoseconds>(1e9 / p.get_positive("heartbeat_rate_hz"));
  poll_ms_ = static_cast<int>(p.get_in_range("io_poll_ms", 1, 100));
  max_reads_per_wake_ = static_cast<int>(p.get_in_range("io_max_reads_per_wake", 1, 100000));
  io_fifo_priority_ = static_cast<int>(p.get_in_range("io_fifo_priority", 0, 98));
  request_offboard_ = p.get_bool("request_offboard");
  offboard_after_ns_ = ms(1000.0 * p.get_in_range("request_offboard_after_s", 0, 600));

  inbound_settings_.link_timeout_ns = safety_.link_timeout_ns;
  inbound_settings_.boot_time_backstep_ns = ms(p.get_positive("boot_time_backstep_ms"));
  inbound_settings_.gravity_mps2 = attitude_settings_.gravity_mps2;
  inbound_settings_.target_system = target_system_;

  const std::string transport = p.get_string("transport");
  if (transport == "udp") {
    transport_ = std::make_unique<UdpTransport>(
        p.get_string("udp_bind_address"), static_cast<int>(p.get_int("udp_port")),
        p.get_string("remote_address"), static_cast<int>(p.get_int("remote_port")));
  } else if (transport == "serial") {
    transport_ = std::make_unique<SerialTransport>(p.get_string("serial_device"),
                                                   static_cast<int>(p.get_int("serial_baud")));
  } else if (transport == "loopback") {
    LoopbackSettings ls;
    ls.stream_rate_hz = p.get_in_range("loopback_stream_rate_hz", 1, 1000);
    ls.hover_thrust = attitude_settings_.hover_thrust;
    ls.gravity_mps2 = attitude_settings_.gravity_mps2;
    const Params& shared = ctx.shared_params();
    if (shared.has("scene_file") && !shared.get_string("scene_file").empty()) {
      const models::Scene scene = models::load_scene(shared.get_string("scene_file"));
      ls.start_enu_m = scene.start;
      ls.start_yaw_enu_rad = scene.start_yaw_rad;
    }
    loopback_ = std::make_unique<LoopbackAutopilot>(ls);
  } else {
    throw ConfigError(p.where("transport") + ": must be udp, serial or loopback (got '" +
                      transport + "')");
  }
  encoder_ = std::make_unique<Encoder>(id("system_id", 1), id("component_id", 1));
  inbound_ = std::make_unique<Inbound>(inbound_settings_);
  outbound_ = std::make_unique<SpscRing<Outbound>>(16);
  latencies_ns_.reserve(1 << 17);

  command_in_ = &ctx.input<msg::AccelerationCommand>("command");
  horizon_in_ = &ctx.input<msg::PredictedHorizon>("horizon");
  depth_in_ = &ctx.input<msg::DepthFrame>("depth");
  state_out_ = &ctx.output<msg::VehicleState>("state");

  if (!loopback_) io_thread_ = std::thread([this] { io_loop(); });
}

int MavlinkLinkPlugin::bound_port() const {
  const auto* udp = dynamic_cast<const UdpTransport*>(transport_.get());
  return udp ? udp->bound_port() : -1;
}

// ---- step (real-time) ------------------------------------------------------------------

const MavlinkLinkPlugin::Published* MavlinkLinkPlugin::plan_state(Nanoseconds command_t_ns) const {
  // The newest state visible to the MPC at its release (the command's t_ns).
  const Published* best = nullptr;
  for (const Published& p : published_)
    if (p.rx_ns != 0 && p.visible_ns <= command_t_ns &&
        (best == nullptr || p.visible_ns > best->visible_ns))
      best = &p;
  return best;
}

void MavlinkLinkPlugin::queue(const Outbound& out) {
  if (loopback_) {
    ++setpoints_queued_;
    loopback_send(out);
    return;
  }
  if (outbound_->try_push(out)) {
    ++setpoints_queued_;
  } else {
    outbound_dropped_.fetch_add(1, std::memory_order_relaxed);
  }
}

void MavlinkLinkPlugin::step(const StepContext& ctx) {
  const LinkSnapshot* link = nullptr;
  Nanoseconds now = 0;
  if (loopback_) {
    now = ctx.release_ns;  // the loopback autopilot lives on the executive's clock
    loopback_receive(now);
    link = &inbound_->snapshot();
  } else {
    snapshot_box_.refresh();
    link = snapshot_box_.front();
    now = clock_();
  }
  static const LinkSnapshot kEmpty;
  if (link == nullptr) link = &kEmpty;

  const msg::AccelerationCommand* command = command_in_->latest();
  const msg::DepthFrame* depth = depth_in_->latest();

  // The newest vehicle state, on the executive's clock.
  if (link->have_state && link->state_count != state_count_seen_) {
    state_count_seen_ = link->state_count;
    msg::VehicleState s = link->state;
    s.t_ns = ctx.release_ns - std::max<Nanoseconds>(0, now - link->state_rx_ns);
    if (have_sent_command_) s.thrust_accel_mps2 = last_sent_command_.accel_mps2;
    state_out_->publish(s);
    published_[published_next_] = {ctx.deadline_ns, link->state_rx_ns, link->state_time_us};
    published_next_ = (published_next_ + 1) % kStateRing;
    ++states_published_;
  }

  SafetyInputs in;
  in.link = link;
  in.now_mono_ns = now;
  in.release_ns = ctx.release_ns;
  in.command = command;
  in.depth_connected = depth_in_->connected();
  in.depth = depth;
  const BrakeReason reason = check_safety(in, safety_);
  if (reason != last_reason_) {
    if (reason != BrakeReason::kNone) {
      ++brake_events_[static_cast<int>(reason)];
      ctx.warn("mavlink.safety", brake_message(reason));
    }
    last_reason_ = reason;
  }

  Outbound out;
  const double yaw_hold = link->have_state ? link->state.yaw_rad : 0.0;
  if (reason == BrakeReason::kNone) {
    if (command->t_ns == last_command_t_ns_) return;  // the MPC's rate: one per command
    last_command_t_ns_ = command->t_ns;
    last_sent_command_ = *command;
    have_sent_command_ = true;
    if (const Published* from = plan_state(command->t_ns)) {
      out.state_rx_ns = from->rx_ns;
      out.state_time_ms = static_cast<std::uint32_t>(from->time_us / 1000);
    }
    if (mode_ == OutputMode::kPosition) {
      const msg::PredictedHorizon* h = horizon_in_->latest();
      const bool plan = h != nullptr && h->t_ns == command->t_ns && h->steps >= lookahead_steps_;
      out.position = position_setpoint(*command, plan ? &h->position_m[lookahead_steps_] : nullptr,
                                       plan ? &h->velocity_mps[lookahead_steps_] : nullptr,
                                       attitude_settings_.gravity_mps2);
    } else {
      out.attitude = true;
      out.attitude_target =
          attitude_setpoint(command->accel_mps2, command->yaw_rad, attitude_settings_);
    }
    queue(out);
    return;
  }

  ++braked_[static_cast<int>(reason)];
  // Nothing to brake against before the autopilot has been heard.
  if (reason == BrakeReason::kNoLink || reason == BrakeReason::kNoState) return;
  out.state_time_ms = static_cast<std::uint32_t>(link->state_time_us / 1000);
  if (reason == BrakeReason::kPlannerBrake && mode_ == OutputMode::kAttitude) {
    // The MPC's own brake command is fresh: fly it (it knows the obstacles).
    out.attitude = true;
    out.attitude_target =
        attitude_setpoint(command->accel_mps2, command->yaw_rad, attitude_settings_);
  } else if (mode_ == OutputMode::kPosition) {
    out.position = brake_position_setpoint(yaw_hold);
  } else {
    out.attitude = true;
    const Eigen::Vector3d v = link->have_state ? link->state.velocity_mps : Eigen::Vector3d::Zero();
    out.attitude_target =
        attitude_setpoint(brake_accel(v, brake_kp_per_s_, attitude_settings_.gravity_mps2),
                          yaw_hold, attitude_settings_);
  }
  have_sent_command_ = false;  // the thrust estimate falls back to hover
  queue(out);
}

// ---- the I/O thread ----------------------------------------------------------------------

template <typename T>
bool MavlinkLinkPlugin::io_send(const T& message) {
  std::uint8_t buf[kMaxFrameBytes];
  const std::size_t n = encoder_->encode(message, buf);
  if (!transport_->send(buf, n)) {
    send_failures_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  frames_sent_.fetch_add(1, std::memory_order_relaxed);
  return true;
}

void MavlinkLinkPlugin::io_send_heartbeat() {
  Heartbeat hb;
  hb.type = kMavTypeOnboardController;
  hb.autopilot = kMavAutopilotInvalid;
  hb.system_status = kMavStateActive;
  if (io_send(hb)) ++heartbeats_sent_;
}

std::size_t MavlinkLinkPlugin::encode_outbound(Outbound& out, std::uint8_t target_system,
                                               std::uint8_t* buf) {
  if (out.attitude) {
    out.attitude_target.target_system = target_system;
    out.attitude_target.target_component = target_component_;
    out.attitude_target.time_boot_ms = out.state_time_ms;
    return encoder_->encode(out.attitude_target, buf);
  }
  out.position.target_system = target_system;
  out.position.target_component = target_component_;
  out.position.time_boot_ms = out.state_time_ms;
  return encoder_->encode(out.position, buf);
}

void MavlinkLinkPlugin::record_sent(const Outbound& out, Nanoseconds now) {
  ++setpoints_sent_;
  if (stream_start_ns_ < 0 || now - last_setpoint_sent_ns_ > safety_.link_timeout_ns)
    stream_start_ns_ = now;
  last_setpoint_sent_ns_ = now;
  if (out.state_rx_ns != 0 && latencies_ns_.size() < latencies_ns_.capacity())
    latencies_ns_.push_back(now - out.state_rx_ns);
}

void MavlinkLinkPlugin::io_send_outbound(Nanoseconds) {
  Outbound out;
  const LinkSnapshot& s = inbound_->snapshot();
  const std::uint8_t system = target_system_ != 0 ? target_system_ : s.autopilot_sysid;
  std::uint8_t buf[kMaxFrameBytes];
  while (outbound_->try_pop(out)) {
    const std::size_t n = encode_outbound(out, system, buf);
    if (!transport_->send(buf, n)) {
      send_failures_.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    frames_sent_.fetch_add(1, std::memory_order_relaxed);
    record_sent(out, clock_());
  }
}

void MavlinkLinkPlugin::loopback_receive(Nanoseconds now) {
  loopback_now_ = now;
  loopback_->advance(now, [&](const std::uint8_t* bytes, std::size_t n, Nanoseconds sent_at) {
    parser_.feed(bytes, n, [&](const Frame& f) { inbound_->on_frame(f, sent_at); });
  });
  inbound_->snapshot().parser = parser_.counters();
}

void MavlinkLinkPlugin::loopback_send(Outbound out) {
  const LinkSnapshot& s = inbound_->snapshot();
  std::uint8_t buf[kMaxFrameBytes];
  const std::size_t n =
      encode_outbound(out, target_system_ != 0 ? target_system_ : s.autopilot_sysid, buf);
  loopback_->receive(buf, n, loopback_now_);
  frames_sent_.fetch_add(1, std::memory_order_relaxed);
  record_sent(out, loopback_now_);
}

void MavlinkLinkPlugin::io_request_offboard(Nanoseconds now) {
  const LinkSnapshot& s = inbound_->snapshot();
  if (!request_offboard_ || !s.have_heartbeat || stream_start_ns_ < 0) return;
  if (now - last_setpoint_sent_ns_ > safety_.link_timeout_ns) return;  // the stream stopped
  if (now - stream_start_ns_ < offboard_after_ns_ || now < next_offboard_try_ns_) return;
  const bool offboard = ((s.heartbeat.custom_mode >> 16) & 0xFF) == kPx4CustomMainModeOffboard;
  if (offboard || offboard_requests_ >= 5) return;
  CommandLong c;
  c.command = kMavCmdDoSetMode;
  c.param1 = kMavModeFlagCustomModeEnabled;
  c.param2 = kPx4CustomMainModeOffboard;
  c.target_system = target_system_ != 0 ? target_system_ : s.autopilot_sysid;
  c.target_component = target_component_;
  c.confirmation = static_cast<std::uint8_t>(offboard_requests_);
  if (io_send(c)) ++offboard_requests_;
  next_offboard_try_ns_ = now + 1'000'000'000;
}

namespace {
bool input_waiting(pollfd pfd) { return ::poll(&pfd, 1, 0) > 0 && (pfd.revents & POLLIN) != 0; }
}  // namespace

void MavlinkLinkPlugin::io_loop() {
  if (io_fifo_priority_ > 0) {
    sched_param param{};
    param.sched_priority = io_fifo_priority_;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
    if (rc == 0) {
      io_priority_granted_.store(io_fifo_priority_);
    } else {
      std::fprintf(stderr,
                   "kestrel: warning: mavlink: io_fifo_priority %d not granted (%s); the I/O "
                   "thread runs at normal priority\n",
                   io_fifo_priority_, std::strerror(rc));
    }
  }
  std::uint8_t buf[2048];
  pollfd pfd{transport_->fd(), POLLIN, 0};
  next_heartbeat_ns_ = clock_();
  while (!stop_io_.load(std::memory_order_acquire)) {
    ::poll(&pfd, 1, poll_ms_);
    bool changed = false;
    int reads = 0;
    for (; reads < max_reads_per_wake_; ++reads) {
      const long n = transport_->receive(buf, sizeof buf);
      if (n <= 0) break;
      const Nanoseconds now = clock_();
      parser_.feed(buf, static_cast<std::size_t>(n), [&](const Frame& f) {
        if (inbound_->on_frame(f, now)) transport_->lock_remote_to_last_source();
      });
      changed = true;
    }
    if (changed) {
      inbound_->snapshot().parser = parser_.counters();
      snapshot_box_.write(inbound_->snapshot());
      reads_.fetch_add(1, std::memory_order_release);
    }
    const Nanoseconds now = clock_();
    io_send_outbound(now);
    if (now >= next_heartbeat_ns_ && transport_->has_remote()) {
      io_send_heartbeat();
      next_heartbeat_ns_ = now + heartbeat_period_ns_;
    }
    io_request_offboard(now);
    if (reads == max_reads_per_wake_ && input_waiting(pfd)) {
      // More than the budget in one wake: a flood, not an autopilot. Yield the core.
      read_budget_hits_.fetch_add(1, std::memory_order_relaxed);
      std::this_thread::sleep_for(std::chrono::milliseconds(poll_ms_));
    }
  }
  inbound_->snapshot().parser = parser_.counters();
  final_snapshot_ = inbound_->snapshot();
}

void MavlinkLinkPlugin::stop() {
  if (stopped_) return;
  if (loopback_) {
    stopped_ = true;
    final_snapshot_ = inbound_->snapshot();
    return;
  }
  if (!io_thread_.joinable()) return;
  stopped_ = true;
  stop_io_.store(true, std::memory_order_release);
  io_thread_.join();
}

void MavlinkLinkPlugin::report(Report& r) const {
  const LinkSnapshot& s = final_snapshot_;
  r.add("mavlink_transport", transport_  ? transport_->describe()
                             : loopback_ ? std::string("loopback (an autopilot inside the link)")
                                         : std::string("none"));
  r.add("mavlink_frames_received", static_cast<std::int64_t>(s.parser.frames));
  r.add("mavlink_unknown_frames", static_cast<std::int64_t>(s.parser.unknown));
  r.add("mavlink_bad_crc_frames", static_cast<std::int64_t>(s.parser.bad_crc));
  r.add("mavlink_incompatible_frames", static_cast<std::int64_t>(s.parser.incompatible));
  r.add("mavlink_junk_bytes", static_cast<std::int64_t>(s.parser.junk_bytes));
  r.add("mavlink_sequence_gaps", static_cast<std::int64_t>(s.sequence_gaps));
  r.add("mavlink_nonfinite_dropped", static_cast<std::int64_t>(s.nonfinite_dropped));
  r.add("mavlink_unsupported_frame", static_cast<std::int64_t>(s.unsupported_frame));
  r.add("mavlink_autopilot_reboots", static_cast<std::int64_t>(s.reboots));
  r.add("mavlink_states_received", static_cast<std::int64_t>(s.state_count));
  r.add("mavlink_states_published", states_published_);
  r.add("mavlink_setpoints_queued", setpoints_queued_);
  r.add("mavlink_setpoints_sent", static_cast<std::int64_t>(setpoints_sent_));
  r.add("mavlink_heartbeats_sent", static_cast<std::int64_t>(heartbeats_sent_));
  r.add("mavlink_send_failures", static_cast<std::int64_t>(send_failures_.load()));
  r.add("mavlink_read_budget_hits", static_cast<std::int64_t>(read_budget_hits_.load()));
  r.add("mavlink_outbound_dropped", static_cast<std::int64_t>(outbound_dropped_.load()));
  r.add("mavlink_offboard_requests", static_cast<std::int64_t>(offboard_requests_));
  r.add("mavlink_io_fifo_priority", static_cast<std::int64_t>(io_priority_granted_.load()));
  for (int i = 1; i < kBrakeReasons; ++i) {
    const std::string name = to_string(static_cast<BrakeReason>(i));
    r.add("mavlink_brake_steps_" + name, braked_[i]);
    r.add("mavlink_brake_events_" + name, brake_events_[i]);
  }
  std::vector<Nanoseconds> l = latencies_ns_;
  r.add("mavlink_latency_samples", static_cast<std::int64_t>(l.size()));
  double median_ms = 0, p99_ms = 0;
  if (!l.empty()) {
    std::sort(l.begin(), l.end());
    const auto at = [&](double q) {
      return static_cast<double>(
                 l[std::min(l.size() - 1, static_cast<std::size_t>(q * l.size()))]) *
             1e-6;
    };
    median_ms = at(0.5);
    p99_ms = at(0.99);
    r.add("mavlink_latency_state_to_setpoint_median_ms", median_ms);
    r.add("mavlink_latency_state_to_setpoint_p99_ms", p99_ms);
    r.add("mavlink_latency_state_to_setpoint_max_ms", static_cast<double>(l.back()) * 1e-6);
  }

  // The console line: every safety count of the link (all of them are fields above too).
  char text[512];
  std::snprintf(text, sizeof text,
                "%llu states in, %llu setpoints sent (%llu send failures); frames %llu good, %llu "
                "unknown, %llu bad CRC, %llu incompatible, %llu junk bytes; %llu NaN/inf "
                "dropped, %llu autopilot reboots; latency state->setpoint median %.1f ms, p99 "
                "%.1f ms (%zu)",
                static_cast<unsigned long long>(s.state_count),
                static_cast<unsigned long long>(setpoints_sent_),
                static_cast<unsigned long long>(send_failures_.load()),
                static_cast<unsigned long long>(s.parser.frames),
                static_cast<unsigned long long>(s.parser.unknown),
                static_cast<unsigned long long>(s.parser.bad_crc),
                static_cast<unsigned long long>(s.parser.incompatible),
                static_cast<unsigned long long>(s.parser.junk_bytes),
                static_cast<unsigned long long>(s.nonfinite_dropped),
                static_cast<unsigned long long>(s.reboots), median_ms, p99_ms, l.size());
  std::string line = text;
  line += "; brakes (times/steps):";
  for (int i = 1; i < kBrakeReasons; ++i) {
    std::snprintf(text, sizeof text, " %s %lld/%lld", to_string(static_cast<BrakeReason>(i)),
                  static_cast<long long>(brake_events_[i]), static_cast<long long>(braked_[i]));
    line += text;
  }
  r.set_console_line(line);
}

KESTREL_REGISTER_PLUGIN("mavlink", MavlinkLinkPlugin);
KESTREL_REGISTER_PLUGIN_DEFAULTS("mavlink", kestrel_mavlink_yaml, "plugins/mavlink/mavlink.yaml");

}  // namespace kestrel::mavlink
