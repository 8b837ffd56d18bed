#include "models/trajectory/plausibility.hpp"

#include <algorithm>
#include <cstdio>
#include <vector>

#include "executive/base/error.hpp"
#include "executive/base/params.hpp"
#include "executive/base/time_format.hpp"

extern const char kestrel_trajectory_plausibility_yaml[];

namespace kestrel::models {
namespace {

std::string number(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

// What the likely misreading is, for the message.
std::string time_hint(const Trajectory& t) {
  if (t.format == TrajectoryFormat::kEuroc)
    return "; EuRoC timestamps are nanoseconds and these look like microseconds: a headerless "
           "PX4 CSV (ulog2csv) is not EuRoC, verify the .ulg itself";
  return "; the time column's unit looks wrong (check --format)";
}
std::string position_hint() {
  return "; a position column that is not metres (latitude/longitude?), the wrong columns "
         "(check --format) or a glitch in the log";
}

}  // namespace

PlausibilityLimits plausibility_limits(const std::string& yaml_overlay) {
  Params p = Params::from_text(kestrel_trajectory_plausibility_yaml,
                               "models/params/trajectory_plausibility.yaml");
  if (!yaml_overlay.empty()) p = Params::overlay(p, Params::from_text(yaml_overlay, "--limits"));
  PlausibilityLimits out;
  out.max_speed_mps = p.get_positive("max_speed_mps");
  out.max_sample_rate_hz = p.get_positive("max_sample_rate_hz");
  out.min_sample_rate_hz = p.get_positive("min_sample_rate_hz");
  out.max_duration_s = p.get_positive("max_duration_s");
  return out;
}

void check_plausible_flight(const Trajectory& t, const PlausibilityLimits& limits) {
  const auto& s = t.samples;
  if (s.size() < 2) return;
  const std::string where = t.path + ": not a plausible flight (" +
                            std::string(trajectory_format_name(t.format)) + ", " +
                            std::to_string(s.size()) + " samples): ";
  const double duration_s = t.duration_s();
  std::vector<double> dt;
  dt.reserve(s.size() - 1);
  for (std::size_t i = 1; i < s.size(); ++i)
    dt.push_back(1e-9 * static_cast<double>(s[i].t_ns - s[i - 1].t_ns));
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  const double median_dt_s = dt[dt.size() / 2];
  if (duration_s > limits.max_duration_s)
    throw ConfigError(where + "duration " + number("%.6g", duration_s) +
                      " s exceeds max_duration_s " + number("%g", limits.max_duration_s) +
                      time_hint(t));
  const double rate_hz = median_dt_s > 0 ? 1.0 / median_dt_s : 1e30;
  if (rate_hz > limits.max_sample_rate_hz)
    throw ConfigError(where + "median sample rate " + number("%.6g", rate_hz) +
                      " Hz exceeds max_sample_rate_hz " + number("%g", limits.max_sample_rate_hz) +
                      " (duration " + number("%.6g", duration_s) + " s)" + time_hint(t));
  if (rate_hz < limits.min_sample_rate_hz)
    throw ConfigError(where + "median sample rate " + number("%.6g", rate_hz) +
                      " Hz is below min_sample_rate_hz " + number("%g", limits.min_sample_rate_hz) +
                      time_hint(t));
  for (std::size_t i = 1; i < s.size(); ++i) {
    const double step_s = 1e-9 * static_cast<double>(s[i].t_ns - s[i - 1].t_ns);
    const double speed = (s[i].position_m - s[i - 1].position_m).norm() / step_s;
    if (speed > limits.max_speed_mps)
      throw ConfigError(where + "sample " + std::to_string(i + 1) + " (file clock " +
                        shown_seconds(s[i].t_ns) + " s): implied speed " + number("%.6g", speed) +
                        " m/s from sample " + std::to_string(i) + " exceeds max_speed_mps " +
                        number("%g", limits.max_speed_mps) + position_hint());
  }
}

}  // namespace kestrel::models
