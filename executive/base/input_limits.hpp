#pragma once
// The bounds every reader applies to what enters from a file or a flag, so a huge finite
// number is refused with a message (exit 2) instead of crashing a library (FCL, libccd)
// or overflowing a time in nanoseconds. Stated once here; docs/file-formats.md ("Limits")
// lists them.
#include <cstddef>
#include <cstdint>
#include <string>

namespace kestrel {

// |x|, |y|, |z| of any position (scene, trajectory, mesh vertex after scaling) in m.
constexpr double kMaxCoordinateM = 1e6;
// Any length (radius, height, box edge) in m, and the smallest one kept.
constexpr double kMaxLengthM = 1e6;
// Any time span (a run's duration, a period, a trajectory's first-to-last time) in s.
// 1e7 s in ns is 1e16, far from int64's 9.2e18.
constexpr double kMaxSpanS = 1e7;
// Files read whole into memory: YAML (schedule, params, scene), URDF/SDF, meshes.
constexpr std::size_t kMaxConfigFileBytes = std::size_t{64} << 20;  // 64 MiB
// Trajectory files (a 500 Hz log of an hour is ~40 MB).
constexpr std::size_t kMaxTrajectoryFileBytes = std::size_t{512} << 20;  // 512 MiB
// Items read into memory from a file (obstacles, mesh vertices, trajectory samples).
constexpr std::size_t kMaxItems = std::size_t{20'000'000};

// The whole file as bytes; ConfigError naming the file when it cannot be opened or is
// larger than `max_bytes` (checked before reading). `what` names the kind ("scene file").
std::string read_file_limited(const std::string& path, std::size_t max_bytes, const char* what);

// True when |v| <= limit (false for NaN and inf).
inline bool within(double v, double limit) { return v >= -limit && v <= limit; }

// Seconds -> integer nanoseconds for a value already checked to be within kMaxSpanS
// (or any |s| <= 9e9): rounded to the nearest ns. Returns false (and leaves *ns) when s
// is not finite or |s| > max_s, so no float -> integer cast can overflow.
bool seconds_to_ns_checked(double s, double max_s, std::int64_t* ns);

}  // namespace kestrel
