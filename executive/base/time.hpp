#pragma once
// Time in Kestrel is integer nanoseconds. Releases are computed (offset + k * period),
// never accumulated, so a task does not drift however long it runs.
#include <cstdint>

namespace kestrel {

using Nanoseconds = std::int64_t;

constexpr Nanoseconds kNanosecondsPerSecond = 1'000'000'000;

// Period of a rate in Hz, rounded to the nearest nanosecond (30 Hz -> 33'333'333 ns).
constexpr Nanoseconds period_from_rate_hz(double rate_hz) {
  return static_cast<Nanoseconds>(1e9 / rate_hz + 0.5);
}

// The k-th release of a task: exact integer arithmetic, no accumulated error.
constexpr Nanoseconds release_time(Nanoseconds offset, Nanoseconds period, std::int64_t k) {
  return offset + k * period;
}

constexpr double to_seconds(Nanoseconds t) { return static_cast<double>(t) * 1e-9; }
constexpr Nanoseconds from_seconds(double s) {
  return static_cast<Nanoseconds>(s * 1e9 + (s >= 0 ? 0.5 : -0.5));
}

}  // namespace kestrel
