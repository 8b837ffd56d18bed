#pragma once
// How a time is shown to a user, the same way everywhere: `kestrel run`'s outcome and
// flight line, the collision monitor's contact, `kestrel verify`'s report and `kestrel
// eval`'s failures. Seconds with kShownTimeDecimals decimals, rounded half away from zero
// on the integer nanoseconds (no binary floating point in the rounding, so the same
// instant always prints the same digits).
//
// An event on a logged track is shown both relative to the track's first sample and in
// the file's own clock (a run's clock, epoch seconds for EuRoC, microseconds since boot
// for a PX4 log):  "t = 1.5727 s (file clock 1.5747 s)".
//
// The char-buffer forms allocate nothing (a plugin's step() may call them).
#include <cstddef>
#include <string>

#include "executive/base/time.hpp"

namespace kestrel {

// 0.1 ms: finer than a 500 Hz plant step (2 ms), coarse enough that a trajectory written
// with 9 significant digits and read back gives the same digits.
constexpr int kShownTimeDecimals = 4;
// Room for the longest seconds text: sign, 10 integer digits, point, decimals, NUL.
constexpr std::size_t kShownSecondsChars = 24;
// Room for the longest event-time text.
constexpr std::size_t kEventTimeChars = 2 * kShownSecondsChars + 32;

// "1.5727" (no unit) into buf; returns buf. Never writes past size (truncates).
char* format_shown_seconds(Nanoseconds t, char* buf, std::size_t size);
// "t = 1.5727 s (file clock 1.5747 s)" into buf; returns buf.
char* format_event_time(Nanoseconds t_rel, Nanoseconds t_file, char* buf, std::size_t size);

std::string shown_seconds(Nanoseconds t);
std::string event_time(Nanoseconds t_rel, Nanoseconds t_file);

}  // namespace kestrel
