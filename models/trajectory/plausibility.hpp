#pragma once
// Is a trajectory a flight at all? Checked before any verdict (`kestrel verify`), so a file
// read with the wrong units or columns is refused instead of verified: a headerless PX4 CSV
// (timestamps in microseconds) read as EuRoC (nanoseconds) has a sample rate of ~100 kHz and
// implied speeds of km/s; a column of latitudes read as x jumps by kilometres.
//
// Limits in models/trajectory/params/plausibility.yaml (units in the names).
#include <string>

#include "models/trajectory/trajectory.hpp"

namespace kestrel::models {

struct PlausibilityLimits {
  double max_speed_mps = 100.0;        // implied by consecutive samples
  double max_sample_rate_hz = 5000.0;  // median over the track
  double min_sample_rate_hz = 0.01;    // median over the track
  double max_duration_s = 86400.0;     // first to last sample
};

// The defaults from the YAML file compiled into the library, overlaid by `yaml_overlay`
// (a YAML mapping of the same keys; empty: none). Throws ConfigError on an unknown key.
PlausibilityLimits plausibility_limits(const std::string& yaml_overlay = "");

// Throws ConfigError naming the file, the sample (and line for text formats is not known
// here: the sample index and its file-clock time are given) and the limit, with a hint at
// the likely misreading. A single-sample track passes.
void check_plausible_flight(const Trajectory& trajectory, const PlausibilityLimits& limits);

}  // namespace kestrel::models
