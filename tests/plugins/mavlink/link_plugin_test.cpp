// The `mavlink` link plugin over a real UDP socket on 127.0.0.1 (ephemeral ports), with
// a fake autopilot socket in the test and a fake monotonic clock, so every safety reaction
// is triggered by the data and the clock the test sets, never by how fast the machine is.
// Each safety test checks the setpoint on the wire: with the reaction removed, the plan's
// setpoint would be sent instead of the brake and the test fails.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <new>
#include <numbers>
#include <thread>
#include <vector>

#include "executive/testing.hpp"
#include "plugins/mavlink/codec.hpp"
#include "plugins/mavlink/frames.hpp"
#include "plugins/mavlink/link_plugin.hpp"

// Allocation counting on the thread that calls step() (the I/O thread is not counted).
// GCC 12 sees the replaced new/delete inlined into each other and warns (a false positive:
// both go to malloc/free).
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
thread_local bool t_counting = false;
thread_local long t_allocations = 0;
void* operator new(std::size_t n) {
  if (t_counting) ++t_allocations;
  void* p = std::malloc(n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace kestrel::mavlink {
namespace {

std::atomic<Nanoseconds> g_now{1'000'000'000};
Nanoseconds fake_clock() { return g_now.load(); }
constexpr Nanoseconds kMs = 1'000'000;

// The autopilot's end: a UDP socket that sends to the link and reads what it sends back.
class FakeAutopilot {
 public:
  FakeAutopilot() : encoder_(1, 1) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = 0;
    inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
    ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
  }
  ~FakeAutopilot() { ::close(fd_); }
  void connect_to(int port) {
    to_.sin_family = AF_INET;
    to_.sin_port = htons(static_cast<std::uint16_t>(port));
    inet_pton(AF_INET, "127.0.0.1", &to_.sin_addr);
  }
  void send_bytes(const std::vector<std::uint8_t>& b) {
    ::sendto(fd_, b.data(), b.size(), 0, reinterpret_cast<sockaddr*>(&to_), sizeof to_);
  }
  template <typename T>
  std::vector<std::uint8_t> frame(const T& m) {
    std::uint8_t buf[kMaxFrameBytes];
    const std::size_t n = encoder_.encode(m, buf);
    return {buf, buf + n};
  }
  Encoder& encoder() { return encoder_; }
  void reset_encoder() { encoder_ = Encoder(1, 1); }
  // Frames received within `wait_ms`.
  std::vector<Frame> receive(int wait_ms) {
    std::vector<Frame> frames;
    std::uint8_t buf[2048];
    pollfd p{fd_, POLLIN, 0};
    while (::poll(&p, 1, wait_ms) > 0) {
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) break;
      parser_.feed(buf, static_cast<std::size_t>(n), [&](const Frame& f) { frames.push_back(f); });
      wait_ms = 20;
    }
    return frames;
  }

 private:
  int fd_;
  sockaddr_in to_{};
  Encoder encoder_;
  Parser parser_;
};

Heartbeat px4_heartbeat() {
  Heartbeat hb;
  hb.type = kMavTypeQuadrotor;
  hb.autopilot = kMavAutopilotPx4;
  hb.system_status = kMavStateActive;
  return hb;
}

// PX4-like ODOMETRY: local NED, velocity in body FRD.
Odometry odometry(const Eigen::Vector3d& p_ned, const Eigen::Quaterniond& q_ned_frd,
                  const Eigen::Vector3d& v_ned, std::uint64_t time_usec) {
  Odometry o;
  o.time_usec = time_usec;
  o.x = static_cast<float>(p_ned.x());
  o.y = static_cast<float>(p_ned.y());
  o.z = static_cast<float>(p_ned.z());
  o.q = {static_cast<float>(q_ned_frd.w()), static_cast<float>(q_ned_frd.x()),
         static_cast<float>(q_ned_frd.y()), static_cast<float>(q_ned_frd.z())};
  const Eigen::Vector3d v_body = q_ned_frd.conjugate() * v_ned;
  o.vx = static_cast<float>(v_body.x());
  o.vy = static_cast<float>(v_body.y());
  o.vz = static_cast<float>(v_body.z());
  o.pose_covariance[0] = std::numeric_limits<float>::quiet_NaN();  // "unknown", as PX4 sends
  o.frame_id = kMavFrameLocalNed;
  o.child_frame_id = kMavFrameBodyFrd;
  return o;
}

class LinkTest : public ::testing::Test {
 protected:
  void start(const std::string& extra_params = "", bool connect_depth = false) {
    g_now = 1'000'000'000;
    Params params =
        Params::from_text("udp_bind_address: 127.0.0.1\nudp_port: 0\n" + extra_params, "test");
    ctx_ = std::make_unique<PluginContext>("mavlink", params, 10 * kMs);
    plugin_.set_clock(&fake_clock);
    plugin_.configure(*ctx_);
    ctx_->find_input<msg::AccelerationCommand>("command")->bind(&command_);
    ctx_->find_input<msg::PredictedHorizon>("horizon")->bind(&horizon_);
    if (connect_depth) ctx_->find_input<msg::DepthFrame>("depth")->bind(&depth_);
    ap_.connect_to(plugin_.bound_port());
  }
  void TearDown() override { plugin_.stop(); }

  // Sends a datagram and waits until the I/O thread has handed it to step().
  void deliver(const std::vector<std::uint8_t>& bytes) {
    const std::uint64_t before = plugin_.datagrams_received();
    ap_.send_bytes(bytes);
    for (int i = 0; i < 2000 && plugin_.datagrams_received() == before; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    ASSERT_GT(plugin_.datagrams_received(), before) << "the link never read the datagram";
  }
  void heartbeat() { deliver(ap_.frame(px4_heartbeat())); }
  void state(const Eigen::Vector3d& p_ned, std::uint64_t time_usec,
             const Eigen::Vector3d& v_ned = Eigen::Vector3d::Zero()) {
    deliver(ap_.frame(odometry(p_ned, Eigen::Quaterniond::Identity(), v_ned, time_usec)));
  }
  // One link step at release t with a fresh MPC command (when `fresh`).
  void step(Nanoseconds release, bool fresh_command = true) {
    if (fresh_command) {
      msg::AccelerationCommand c;
      c.t_ns = release;
      c.accel_mps2 = Eigen::Vector3d(1.0, 2.0, 9.81 + 0.5);
      c.yaw_rad = 0.25;
      c.source = msg::CommandSource::kMpc;
      command_.push(c);
    }
    ctx_->find_output<msg::VehicleState>("state")->clear_staged();
    plugin_.step(testing::step_at(release, 10 * kMs));
  }
  // The setpoints the autopilot received since the last call.
  std::vector<SetPositionTargetLocalNed> setpoints() {
    std::vector<SetPositionTargetLocalNed> out;
    for (const Frame& f : ap_.receive(200)) {
      SetPositionTargetLocalNed sp;
      if (decode(f, sp)) out.push_back(sp);
      received_ids_.push_back(f.msgid);
    }
    return out;
  }
  static bool is_brake(const SetPositionTargetLocalNed& sp) {
    return (sp.type_mask & kIgnorePosition) == kIgnorePosition &&
           (sp.type_mask & kIgnoreAcceleration) == kIgnoreAcceleration &&
           (sp.type_mask & kIgnoreVelocity) == 0 && sp.vx == 0 && sp.vy == 0 && sp.vz == 0;
  }
  static bool is_plan(const SetPositionTargetLocalNed& sp) {
    return (sp.type_mask & kIgnoreAcceleration) == 0;
  }
  // Heartbeat + a fresh state at the fake time, then a plan setpoint goes out.
  void fly_normally(Nanoseconds release, std::uint64_t boot_us) {
    heartbeat();
    state({1, 2, -3}, boot_us);
    step(release);
    const auto sps = setpoints();
    ASSERT_EQ(sps.size(), 1u);
    ASSERT_TRUE(is_plan(sps[0]));
    ASSERT_EQ(plugin_.last_reason(), BrakeReason::kNone);
  }

  MavlinkLinkPlugin plugin_;
  std::unique_ptr<PluginContext> ctx_;
  testing::Feed<msg::AccelerationCommand> command_;
  testing::Feed<msg::PredictedHorizon> horizon_;
  testing::Feed<msg::DepthFrame> depth_;
  FakeAutopilot ap_;
  std::vector<std::uint32_t> received_ids_;
};

TEST_F(LinkTest, StateInEnuAndSetpointOutInNedAtTheMpcRate) {
  start();
  heartbeat();
  // Facing east, flying north at 2 m/s, 3 m up, 1 m north, 2 m east.
  const Eigen::Quaterniond facing_east(
      Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()));
  deliver(ap_.frame(odometry({1, 2, -3}, facing_east, {2, 0, 0}, 5'000'000)));
  step(100 * kMs);
  const auto& staged = ctx_->find_output<msg::VehicleState>("state")->staged();
  ASSERT_EQ(staged.size(), 1u);
  const msg::VehicleState& s = staged[0];
  EXPECT_NEAR((s.position_m - Eigen::Vector3d(2, 1, 3)).norm(), 0, 1e-6);
  EXPECT_NEAR((s.velocity_mps - Eigen::Vector3d(0, 2, 0)).norm(), 0, 1e-5);
  EXPECT_NEAR(s.yaw_rad, 0.0, 1e-6);  // east in ENU
  EXPECT_LE(s.t_ns, 100 * kMs);

  const auto sps = setpoints();
  ASSERT_EQ(sps.size(), 1u);
  const SetPositionTargetLocalNed& sp = sps[0];
  EXPECT_EQ(sp.coordinate_frame, kMavFrameLocalNed);
  EXPECT_EQ(sp.target_system, 1);
  EXPECT_EQ(sp.target_component, 1);
  // Command (ENU, gravity included) (1, 2, 10.31) -> PX4 (north 2, east 1, down -0.5).
  EXPECT_NEAR(sp.afx, 2.0, 1e-5);
  EXPECT_NEAR(sp.afy, 1.0, 1e-5);
  EXPECT_NEAR(sp.afz, -0.5, 1e-5);
  EXPECT_NEAR(sp.yaw, std::numbers::pi / 2 - 0.25, 1e-6);
  EXPECT_EQ(sp.type_mask & kIgnorePosition, kIgnorePosition);  // no plan on the horizon port
  // Same command again: nothing sent (one setpoint per MPC command).
  step(110 * kMs, false);
  EXPECT_TRUE(setpoints().empty());
  // Never arms, never switches mode: only HEARTBEAT and setpoints on the wire.
  for (std::uint32_t id : received_ids_)
    EXPECT_TRUE(id == kHeartbeat || id == kSetPositionTargetLocalNed) << id;
}

TEST_F(LinkTest, StepAllocatesNothing) {
  start();
  heartbeat();
  state({1, 2, -3}, 1000);
  step(10 * kMs);  // the first step (warm-up)
  long allocations = 0;
  for (int i = 0; i < 50; ++i) {
    msg::AccelerationCommand c;
    c.t_ns = (20 + 10 * i) * kMs;
    c.source = msg::CommandSource::kMpc;
    command_.push(c);                 // the hand feed allocates: outside the counted region
    if (i == 20) g_now += 200 * kMs;  // stale from here on: the brake path too
    if (i % 5 == 0 && i < 20) state({1, 2, -3}, 2000 + i * 1000);
    ctx_->find_output<msg::VehicleState>("state")->clear_staged();
    t_allocations = 0;
    t_counting = true;
    plugin_.step(testing::step_at(c.t_ns, 10 * kMs));
    t_counting = false;
    allocations += t_allocations;
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(plugin_.braked_steps(BrakeReason::kStaleState), 0);
  EXPECT_GT(plugin_.setpoints_queued(), 20);
}

TEST_F(LinkTest, PlanPositionAndVelocityFromTheHorizon) {
  start();
  heartbeat();
  state({0, 0, -1}, 1000);
  msg::PredictedHorizon h;
  h.t_ns = 50 * kMs;
  h.steps = 30;
  h.position_m[1] = Eigen::Vector3d(0.5, 0.1, 1.0);
  h.velocity_mps[1] = Eigen::Vector3d(3.0, 0.2, 0.0);
  horizon_.push(h);
  step(50 * kMs);
  const auto sps = setpoints();
  ASSERT_EQ(sps.size(), 1u);
  EXPECT_EQ(sps[0].type_mask, kIgnoreYawRate);
  EXPECT_NEAR(sps[0].x, 0.1, 1e-6);
  EXPECT_NEAR(sps[0].y, 0.5, 1e-6);
  EXPECT_NEAR(sps[0].z, -1.0, 1e-6);
  EXPECT_NEAR(sps[0].vx, 0.2, 1e-6);
  EXPECT_NEAR(sps[0].vy, 3.0, 1e-6);
}

TEST_F(LinkTest, LocalPositionAndAttitudeWhenNoOdometry) {
  start();
  heartbeat();
  AttitudeQuaternion aq;  // identity: facing north
  aq.time_boot_ms = 10;
  deliver(ap_.frame(aq));
  LocalPositionNed lp;
  lp.time_boot_ms = 11;
  lp.x = 4;
  lp.vx = 1;
  deliver(ap_.frame(lp));
  step(10 * kMs);
  const auto& staged = ctx_->find_output<msg::VehicleState>("state")->staged();
  ASSERT_EQ(staged.size(), 1u);
  EXPECT_NEAR((staged[0].position_m - Eigen::Vector3d(0, 4, 0)).norm(), 0, 1e-6);
  EXPECT_NEAR((staged[0].velocity_mps - Eigen::Vector3d(0, 1, 0)).norm(), 0, 1e-6);
  EXPECT_NEAR(staged[0].yaw_rad, std::numbers::pi / 2, 1e-6);
}

TEST_F(LinkTest, StaleStateBrakes) {
  start();
  fly_normally(100 * kMs, 1000);
  g_now += 150 * kMs;  // state_timeout_ms 100; the heartbeat is still within 1500
  step(110 * kMs);
  const auto sps = setpoints();
  ASSERT_EQ(sps.size(), 1u);
  EXPECT_TRUE(is_brake(sps[0]));
  EXPECT_EQ(plugin_.last_reason(), BrakeReason::kStaleState);
  EXPECT_EQ(plugin_.brake_events(BrakeReason::kStaleState), 1);
  // A fresh state: back to the plan.
  state({1, 2, -3}, 200'000);
  step(120 * kMs);
  const auto again = setpoints();
  ASSERT_EQ(again.size(), 1u);
  EXPECT_TRUE(is_plan(again[0]));
}

TEST_F(LinkTest, SilentLinkBrakes) {
  start();
  fly_normally(100 * kMs, 1000);
  g_now += 1600 * kMs;           // no HEARTBEAT for 1.6 s > link_timeout_ms 1500
  state({1, 2, -3}, 1'700'000);  // the state itself is fresh
  step(110 * kMs);
  const auto sps = setpoints();
  ASSERT_EQ(sps.size(), 1u);
  EXPECT_TRUE(is_brake(sps[0]));
  EXPECT_EQ(plugin_.last_reason(), BrakeReason::kLinkLost);
}

TEST_F(LinkTest, NonFiniteInputIsDroppedAndBrakes) {
  start();
  fly_normally(100 * kMs, 1000);
  Odometry bad = odometry({1, 2, -3}, Eigen::Quaterniond::Identity(), {0, 0, 0}, 2000);
  bad.vy = std::numeric_limits<float>::infinity();
  deliver(ap_.frame(bad));
  step(110 * kMs);
  const auto sps = setpoints();
  ASSERT_EQ(sps.size(), 1u);
  EXPECT_TRUE(is_brake(sps[0]));
  EXPECT_EQ(plugin_.last_reason(), BrakeReason::kNonFinite);
  // The bad message was not used as the state.
  EXPECT_TRUE(ctx_->find_output<msg::VehicleState>("state")->staged().empty());
  state({1, 2, -3}, 3000);
  step(120 * kMs);
  const auto again = setpoints();
  ASSERT_EQ(again.size(), 1u);
  EXPECT_TRUE(is_plan(again[0]));
  plugin_.stop();
  Report r;
  plugin_.report(r);
  bool found = false;
  for (const auto& [k, v] : r.fields())
    if (k == "mavlink_nonfinite_dropped") found = v == "1";
  EXPECT_TRUE(found);
}

TEST_F(LinkTest, AutopilotRebootBrakesForTheHoldTime) {
  start();
  fly_normally(100 * kMs, 50'000'000);
  // Boot time back to 0.2 s: a new boot.
  state({0, 0, 0}, 200'000);
  step(110 * kMs);
  auto sps = setpoints();
  ASSERT_EQ(sps.size(), 1u);
  EXPECT_TRUE(is_brake(sps[0]));
  EXPECT_EQ(plugin_.last_reason(), BrakeReason::kReboot);
  // After reboot_hold_ms (1000) with fresh data: the plan again.
  g_now += 1100 * kMs;
  heartbeat();
  state({0, 0, 0}, 1'300'000);
  step(120 * kMs);
  sps = setpoints();
  ASSERT_EQ(sps.size(), 1u);
  EXPECT_TRUE(is_plan(sps[0]));
  EXPECT_EQ(plugin_.brake_events(BrakeReason::kReboot), 1);
}

TEST_F(LinkTest, SequenceRestartAfterSilenceIsAReboot) {
  start();
  for (int i = 0; i < 20; ++i) heartbeat();  // the sequence is now well past 8
  state({1, 2, -3}, 1000);
  step(100 * kMs);
  setpoints();
  g_now += 1700 * kMs;  // silent past link_timeout_ms, then a new process at sequence 0
  ap_.reset_encoder();
  heartbeat();
  state({1, 2, -3}, 2000);
  step(110 * kMs);
  const auto sps = setpoints();
  ASSERT_EQ(sps.size(), 1u);
  EXPECT_TRUE(is_brake(sps[0]));
  EXPECT_EQ(plugin_.last_reason(), BrakeReason::kReboot);
}

TEST_F(LinkTest, NoDepthFrameBrakes) {
  start("", /*connect_depth=*/true);
  heartbeat();
  state({1, 2, -3}, 1000);
  msg::DepthFrame d;
  d.capture_ns = 90 * kMs;
  depth_.push(d);
  step(100 * kMs);
  auto sps = setpoints();
  ASSERT_EQ(sps.size(), 1u);
  EXPECT_TRUE(is_plan(sps[0]));
  state({1, 2, -3}, 2000);
  step(400 * kMs);  // the newest frame is 310 ms old > depth_timeout_ms 200
  sps = setpoints();
  ASSERT_EQ(sps.size(), 1u);
  EXPECT_TRUE(is_brake(sps[0]));
  EXPECT_EQ(plugin_.last_reason(), BrakeReason::kNoDepth);
}

TEST_F(LinkTest, StalePlanIsNeverSent) {
  start();
  fly_normally(100 * kMs, 1000);
  // The MPC stopped: its newest command is 150 ms old at this release.
  msg::AccelerationCommand old;
  old.t_ns = 105 * kMs;
  old.source = msg::CommandSource::kMpc;
  command_.push(old);
  state({1, 2, -3}, 2000);
  step(255 * kMs, false);
  const auto sps = setpoints();
  ASSERT_EQ(sps.size(), 1u);
  EXPECT_TRUE(is_brake(sps[0]));
  EXPECT_EQ(plugin_.last_reason(), BrakeReason::kStaleCommand);
}

TEST_F(LinkTest, GarbageFloodIsCountedAndTheLinkKeepsWorking) {
  start();
  heartbeat();
  std::vector<std::uint8_t> junk;
  std::uint32_t x = 7;
  for (int i = 0; i < 4000; ++i) {
    x = x * 1664525u + 1013904223u;
    junk.push_back(static_cast<std::uint8_t>(i % 50 == 0 ? kStxV2 : x >> 24));
  }
  for (int k = 0; k < 5; ++k) {
    auto cut = ap_.frame(odometry({0, 0, 0}, Eigen::Quaterniond::Identity(), {0, 0, 0}, 1000));
    cut.resize(cut.size() / 3);
    junk.insert(junk.end(), cut.begin(), cut.end());
  }
  for (int k = 0; k < 10; ++k) deliver(junk);
  state({1, 2, -3}, 5000);
  step(100 * kMs);
  const auto sps = setpoints();
  ASSERT_EQ(sps.size(), 1u);
  EXPECT_TRUE(is_plan(sps[0]));
  const LinkSnapshot* s = plugin_.snapshot();
  ASSERT_NE(s, nullptr);
  EXPECT_GT(s->parser.junk_bytes, 10000u);
  EXPECT_GT(s->parser.bad_crc + s->parser.unknown, 0u);
}

// A burst above the per-wake read budget: the I/O thread yields (counted) instead of
// spinning at its priority, reads every datagram in later wakes, and the link flies on.
TEST_F(LinkTest, AFloodPastTheReadBudgetYieldsAndLosesNothing) {
  start("io_max_reads_per_wake: 1\n");
  heartbeat();
  const std::uint64_t before = plugin_.datagrams_received();
  const auto hb = ap_.frame(px4_heartbeat());
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < 50; ++k) ap_.send_bytes(hb);
  for (int i = 0; i < 3000 && plugin_.datagrams_received() < before + 50; ++i)
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  const auto waited_ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - t0)
          .count();
  EXPECT_EQ(plugin_.datagrams_received(), before + 50);
  const std::uint64_t hits = plugin_.read_budget_hits();
  EXPECT_GE(hits, 1u);
  // Each hit sleeps io_poll_ms (1 ms): a lower bound that holds on any host.
  EXPECT_GE(static_cast<std::uint64_t>(waited_ms), hits);
  state({1, 2, -3}, 5000);
  step(100 * kMs);
  const auto sps = setpoints();
  ASSERT_EQ(sps.size(), 1u);
  EXPECT_TRUE(is_plan(sps[0]));
}

TEST_F(LinkTest, AttitudeModeSendsAttitudeAndThrust) {
  start("output_mode: attitude\n");
  heartbeat();
  state({0, 0, -1}, 1000);
  step(100 * kMs);
  std::vector<SetAttitudeTarget> targets;
  for (const Frame& f : ap_.receive(200)) {
    SetAttitudeTarget t;
    if (decode(f, t)) targets.push_back(t);
  }
  ASSERT_EQ(targets.size(), 1u);
  const SetAttitudeTarget expected =
      attitude_setpoint(Eigen::Vector3d(1.0, 2.0, 10.31), 0.25, AttitudeTargetSettings{});
  for (int i = 0; i < 4; ++i) EXPECT_FLOAT_EQ(targets[0].q[i], expected.q[i]);
  EXPECT_FLOAT_EQ(targets[0].thrust, expected.thrust);
  EXPECT_EQ(targets[0].type_mask, 0x07);
}

TEST_F(LinkTest, OffboardRequestedOnlyWhenAllowedAfterTheStatedTime) {
  start("request_offboard: true\nrequest_offboard_after_s: 0.5\n");
  heartbeat();
  auto commands = [&] {
    int n = 0;
    for (const Frame& f : ap_.receive(100)) {
      CommandLong c;
      if (decode(f, c)) {
        EXPECT_EQ(c.command, kMavCmdDoSetMode);
        EXPECT_EQ(c.param2, 6.0f);  // PX4 OFFBOARD
        ++n;
      }
    }
    return n;
  };
  for (int i = 0; i < 4; ++i) {  // 0.3 s of stream: too early
    g_now += 100 * kMs;
    heartbeat();
    state({0, 0, -1}, 1000 + i * 100'000);
    step((100 + 10 * i) * kMs);
    EXPECT_EQ(commands(), 0);
  }
  int total = 0;
  for (int i = 0; i < 4; ++i) {
    g_now += 100 * kMs;
    heartbeat();
    state({0, 0, -1}, 500'000 + i * 100'000);
    step((200 + 10 * i) * kMs);
    total += commands();
  }
  EXPECT_EQ(total, 1);
}

// Each setpoint names the state it was made from (time_boot_ms = that state's ODOMETRY
// time_usec / 1000): for a plan, the newest state visible at the MPC's release, not a
// newer one the link received since (the autopilot side measures the latency with it).
TEST_F(LinkTest, SetpointNamesTheStateThePlanStartedFrom) {
  start();
  heartbeat();
  state({1, 2, -3}, 5'000'000);
  step(100 * kMs, false);  // publishes the 5 s state, visible at 110 ms; no command: brake
  auto sps = setpoints();
  ASSERT_EQ(sps.size(), 1u);
  EXPECT_TRUE(is_brake(sps[0]));
  EXPECT_EQ(sps[0].time_boot_ms, 5000u);  // a brake: the newest state
  state({1, 2, -3}, 6'000'000);
  step(120 * kMs);  // the MPC released at 120 ms saw the 5 s state, not the 6 s one
  sps = setpoints();
  ASSERT_EQ(sps.size(), 1u);
  ASSERT_TRUE(is_plan(sps[0]));
  EXPECT_EQ(sps[0].time_boot_ms, 5000u);
}

// The loopback autopilot: PX4's stream and its offboard behaviour, in MAVLink bytes.
TEST(LoopbackAutopilot, StreamsOdometryAndHeartbeatAndFliesTheSetpoint) {
  LoopbackSettings ls;
  ls.start_enu_m = Eigen::Vector3d(1, 2, 1.5);  // NED (2, 1, -1.5)
  LoopbackAutopilot ap(ls);
  Parser parser;
  int heartbeats = 0, odometries = 0;
  Odometry last;
  const auto collect = [&](const std::uint8_t* b, std::size_t n, Nanoseconds sent_at) {
    parser.feed(b, n, [&](const Frame& f) {
      Heartbeat hb;
      if (decode(f, hb)) {
        ++heartbeats;
        EXPECT_EQ(hb.autopilot, kMavAutopilotPx4);
      }
      if (decode(f, last)) {
        EXPECT_EQ(static_cast<Nanoseconds>(last.time_usec) * 1000, sent_at);
        EXPECT_EQ(sent_at, 10 * kMs * odometries);  // 100 Hz from 0
        ++odometries;
      }
    });
  };
  ap.advance(100 * kMs, collect);
  EXPECT_EQ(heartbeats, 1);
  EXPECT_EQ(odometries, 10);
  EXPECT_NEAR(last.x, 2.0, 1e-6);
  EXPECT_NEAR(last.y, 1.0, 1e-6);
  EXPECT_NEAR(last.z, -1.5, 1e-6);
  EXPECT_EQ(parser.counters().bad_crc, 0u);

  // A position setpoint 5 m north, repeated at 30 Hz as the link does: it gets there.
  Encoder link(1, kMavCompIdOnboardComputer);
  SetPositionTargetLocalNed sp;
  sp.x = 7;
  sp.y = 1;
  sp.z = -1.5;
  sp.type_mask = kIgnoreAcceleration | kIgnoreYawRate;
  std::uint8_t frame[kMaxFrameBytes];
  for (Nanoseconds t = 100 * kMs; t < 10'000 * kMs; t += 33 * kMs) {
    ap.receive(frame, link.encode(sp, frame), t);
    ap.advance(t + 33 * kMs, collect);
  }
  EXPECT_EQ(ap.setpoints_received(), 300u);
  EXPECT_NEAR(last.x, 7.0, 0.05);
  EXPECT_NEAR(last.y, 1.0, 0.05);
  EXPECT_NEAR(last.z, -1.5, 0.05);
}

// transport loopback: the link runs on the executive's clock with no socket; the state
// comes back from the autopilot inside it and the plan's setpoint reaches it.
TEST(LoopbackLink, StateInAndSetpointOutOnTheExecutiveClock) {
  MavlinkLinkPlugin plugin;
  PluginContext ctx("mavlink", Params::from_text("transport: loopback\n", "test"), 10 * kMs);
  plugin.configure(ctx);
  testing::Feed<msg::AccelerationCommand> command;
  testing::Feed<msg::PredictedHorizon> horizon;
  ctx.find_input<msg::AccelerationCommand>("command")->bind(&command);
  ctx.find_input<msg::PredictedHorizon>("horizon")->bind(&horizon);
  ASSERT_NE(plugin.loopback(), nullptr);
  EXPECT_EQ(plugin.bound_port(), -1);
  auto* out = ctx.find_output<msg::VehicleState>("state");
  plugin.step(testing::step_at(20 * kMs, 10 * kMs));  // states at 0 and 10 ms: the newest
  EXPECT_EQ(plugin.last_reason(), BrakeReason::kNoCommand);
  EXPECT_EQ(plugin.loopback()->setpoints_received(), 1u);  // the brake
  ASSERT_EQ(out->staged().size(), 1u);
  EXPECT_EQ(out->staged()[0].t_ns, 10 * kMs);  // its send time on the executive's clock
  EXPECT_NEAR((out->staged()[0].position_m - Eigen::Vector3d(0, 0, 1)).norm(), 0, 1e-6);
  msg::AccelerationCommand c;
  c.t_ns = 40 * kMs;
  c.source = msg::CommandSource::kMpc;
  command.push(c);
  out->clear_staged();
  plugin.step(testing::step_at(40 * kMs, 10 * kMs));
  EXPECT_EQ(plugin.last_reason(), BrakeReason::kNone);
  EXPECT_EQ(plugin.loopback()->setpoints_received(), 2u);  // and the plan
  plugin.stop();
  Report r;
  plugin.report(r);
  EXPECT_NE(r.console_line().find("2 setpoints sent"), std::string::npos) << r.console_line();
}

}  // namespace
}  // namespace kestrel::mavlink
