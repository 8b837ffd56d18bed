// MAVLink codec benchmarks (docs/vehicle.md, "Figures"): one message encoded into a frame
// (payload, zero trimming, CRC) and parsed back from it (framing, CRC, zero extension,
// field decode), per message type. The budget is 1 us for encode + decode.
//   bench_mavlink --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <time.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "plugins/mavlink/codec.hpp"

namespace {

using namespace kestrel::mavlink;

template <typename T>
T sample();
template <>
Heartbeat sample() {
  Heartbeat m;
  m.type = kMavTypeQuadrotor;
  m.autopilot = kMavAutopilotPx4;
  m.base_mode = 0x81;
  m.custom_mode = 6u << 16;
  m.system_status = kMavStateActive;
  return m;
}
template <>
AttitudeQuaternion sample() {
  AttitudeQuaternion m;
  m.time_boot_ms = 123456;
  m.q1 = 0.9f;
  m.q2 = 0.1f;
  m.q3 = -0.2f;
  m.q4 = 0.37f;
  m.rollspeed = 0.01f;
  m.pitchspeed = -0.02f;
  m.yawspeed = 0.3f;
  return m;
}
template <>
LocalPositionNed sample() {
  LocalPositionNed m;
  m.time_boot_ms = 123456;
  m.x = 1.5f;
  m.y = -2.5f;
  m.z = -1.2f;
  m.vx = 3.1f;
  m.vy = 0.2f;
  m.vz = -0.1f;
  return m;
}
template <>
CommandLong sample() {
  CommandLong m;
  m.command = kMavCmdDoSetMode;
  m.param1 = 1;
  m.param2 = 6;
  m.target_system = 1;
  m.target_component = 1;
  return m;
}
template <>
SetAttitudeTarget sample() {
  SetAttitudeTarget m;
  m.time_boot_ms = 123456;
  m.q = {0.98f, 0.05f, 0.1f, 0.15f};
  m.thrust = 0.41f;
  m.target_system = 1;
  m.target_component = 1;
  m.type_mask = 7;
  return m;
}
template <>
SetPositionTargetLocalNed sample() {
  SetPositionTargetLocalNed m;
  m.time_boot_ms = 123456;
  m.x = 4.2f;
  m.y = 0.3f;
  m.z = -1.5f;
  m.vx = 4.0f;
  m.vy = 0.1f;
  m.afx = 0.5f;
  m.afz = -0.2f;
  m.yaw = 0.1f;
  m.type_mask = kIgnoreYawRate;
  m.target_system = 1;
  m.target_component = 1;
  return m;
}
template <>
Odometry sample() {
  Odometry m;
  m.time_usec = 123456789;
  m.x = 4.2f;
  m.y = 0.3f;
  m.z = -1.5f;
  m.q = {0.98f, 0.05f, 0.1f, 0.15f};
  m.vx = 4.0f;
  m.vy = 0.1f;
  m.yawspeed = 0.2f;
  m.pose_covariance[0] = 0.01f;
  m.velocity_covariance[0] = 0.02f;
  m.frame_id = kMavFrameLocalNed;
  m.child_frame_id = kMavFrameBodyFrd;
  m.quality = 100;
  return m;
}

template <typename T>
void BM_EncodeDecode(benchmark::State& state) {
  Encoder enc(1, kMavCompIdOnboardComputer);
  Parser parser;
  std::uint8_t frame[kMaxFrameBytes];
  T message = sample<T>();
  T decoded;
  std::int64_t frames = 0;
  for (auto _ : state) {
    const std::size_t n = enc.encode(message, frame);
    parser.feed(frame, n, [&](const Frame& f) { frames += decode(f, decoded) ? 1 : 0; });
    benchmark::DoNotOptimize(decoded);
  }
  if (frames != static_cast<std::int64_t>(state.iterations()))
    state.SkipWithError("a frame was not decoded");
  state.SetItemsProcessed(state.iterations());
}

template <typename T>
void BM_Encode(benchmark::State& state) {
  Encoder enc(1, kMavCompIdOnboardComputer);
  std::uint8_t frame[kMaxFrameBytes];
  const T message = sample<T>();
  for (auto _ : state) {
    benchmark::DoNotOptimize(enc.encode(message, frame));
    benchmark::ClobberMemory();
  }
}

// Per-call wall time of encode + decode, timed one by one (clock_gettime, ~20 ns of its own
// included): the median and the 99th percentile as counters (ns).
std::int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
template <typename T>
void BM_EncodeDecodePercentiles(benchmark::State& state) {
  Encoder enc(1, kMavCompIdOnboardComputer);
  Parser parser;
  std::uint8_t frame[kMaxFrameBytes];
  T message = sample<T>();
  T decoded;
  std::vector<std::int64_t> ns;
  ns.reserve(1 << 20);
  for (auto _ : state) {
    const std::int64_t t0 = now_ns();
    const std::size_t n = enc.encode(message, frame);
    parser.feed(frame, n, [&](const Frame& f) { decode(f, decoded); });
    benchmark::DoNotOptimize(decoded);
    if (ns.size() < ns.capacity()) ns.push_back(now_ns() - t0);
  }
  std::sort(ns.begin(), ns.end());
  if (!ns.empty()) {
    state.counters["p50_ns"] = static_cast<double>(ns[ns.size() / 2]);
    state.counters["p99_ns"] = static_cast<double>(ns[ns.size() * 99 / 100]);
  }
}
BENCHMARK(BM_EncodeDecodePercentiles<Odometry>)->Name("percentiles/ODOMETRY");
BENCHMARK(BM_EncodeDecodePercentiles<SetPositionTargetLocalNed>)
    ->Name("percentiles/SET_POSITION_TARGET_LOCAL_NED");
BENCHMARK(BM_EncodeDecodePercentiles<SetAttitudeTarget>)->Name("percentiles/SET_ATTITUDE_TARGET");
BENCHMARK(BM_EncodeDecodePercentiles<Heartbeat>)->Name("percentiles/HEARTBEAT");

BENCHMARK(BM_EncodeDecode<Heartbeat>)->Name("encode_decode/HEARTBEAT");
BENCHMARK(BM_EncodeDecode<AttitudeQuaternion>)->Name("encode_decode/ATTITUDE_QUATERNION");
BENCHMARK(BM_EncodeDecode<LocalPositionNed>)->Name("encode_decode/LOCAL_POSITION_NED");
BENCHMARK(BM_EncodeDecode<CommandLong>)->Name("encode_decode/COMMAND_LONG");
BENCHMARK(BM_EncodeDecode<SetAttitudeTarget>)->Name("encode_decode/SET_ATTITUDE_TARGET");
BENCHMARK(BM_EncodeDecode<SetPositionTargetLocalNed>)
    ->Name("encode_decode/SET_POSITION_TARGET_LOCAL_NED");
BENCHMARK(BM_EncodeDecode<Odometry>)->Name("encode_decode/ODOMETRY");
BENCHMARK(BM_Encode<Odometry>)->Name("encode/ODOMETRY");
BENCHMARK(BM_Encode<SetPositionTargetLocalNed>)->Name("encode/SET_POSITION_TARGET_LOCAL_NED");

}  // namespace

BENCHMARK_MAIN();
