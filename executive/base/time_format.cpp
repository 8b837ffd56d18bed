#include "executive/base/time_format.hpp"

#include <cinttypes>
#include <cstdio>

namespace kestrel {
namespace {

constexpr std::int64_t power_of_ten(int n) { return n == 0 ? 1 : 10 * power_of_ten(n - 1); }
constexpr std::int64_t kUnitNs = power_of_ten(9 - kShownTimeDecimals);  // one last digit, in ns
constexpr std::int64_t kUnitsPerSecond = power_of_ten(kShownTimeDecimals);

}  // namespace

char* format_shown_seconds(Nanoseconds t, char* buf, std::size_t size) {
  if (size == 0) return buf;
  // Magnitude in units of the last digit, rounded half away from zero; unsigned so that
  // the most negative int64 does not overflow.
  const bool negative = t < 0;
  const std::uint64_t magnitude =
      negative ? static_cast<std::uint64_t>(-(t + 1)) + 1 : static_cast<std::uint64_t>(t);
  const std::uint64_t units = (magnitude + kUnitNs / 2) / kUnitNs;
  const std::uint64_t whole = units / kUnitsPerSecond;
  const std::uint64_t fraction = units % kUnitsPerSecond;
  std::snprintf(buf, size, "%s%" PRIu64 ".%0*" PRIu64, negative && units != 0 ? "-" : "", whole,
                kShownTimeDecimals, fraction);
  return buf;
}

char* format_event_time(Nanoseconds t_rel, Nanoseconds t_file, char* buf, std::size_t size) {
  char rel[kShownSecondsChars], file[kShownSecondsChars];
  std::snprintf(buf, size, "t = %s s (file clock %s s)",
                format_shown_seconds(t_rel, rel, sizeof rel),
                format_shown_seconds(t_file, file, sizeof file));
  return buf;
}

std::string shown_seconds(Nanoseconds t) {
  char buf[kShownSecondsChars];
  return format_shown_seconds(t, buf, sizeof buf);
}

std::string event_time(Nanoseconds t_rel, Nanoseconds t_file) {
  char buf[kEventTimeChars];
  return format_event_time(t_rel, t_file, buf, sizeof buf);
}

}  // namespace kestrel
