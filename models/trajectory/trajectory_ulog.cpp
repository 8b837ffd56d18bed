#include "models/trajectory/trajectory_ulog.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "executive/base/error.hpp"
#include "executive/base/time_format.hpp"

namespace kestrel::models {
namespace {

// Three field indices (x, y, z) under either naming; all -1 when absent.
struct Triple {
  int i[3] = {-1, -1, -1};
  bool ok() const { return i[0] >= 0 && i[1] >= 0 && i[2] >= 0; }
};

Triple find_triple(const UlogTopic& t, const char* a, const char* b, const char* c,
                   const std::string& array) {
  Triple out{{t.field_index(a), t.field_index(b), t.field_index(c)}};
  if (out.ok()) return out;
  for (int k = 0; k < 3; ++k) out.i[k] = t.field_index(array + "[" + std::to_string(k) + "]");
  return out;
}

const UlogTopic* first_instance_with_samples(const UlogFile& log, const std::string& name) {
  for (const UlogTopic* t : log.topic_instances(name))
    if (t->samples() > 0) return t;
  return nullptr;
}

Eigen::Vector3d ned_to_enu(double x, double y, double z) { return {y, x, -z}; }

// Body FRD -> NED (w, x, y, z) as body FLU -> ENU.
Eigen::Quaterniond frd_ned_to_flu_enu(const Eigen::Quaterniond& q_ned_frd) {
  const double h = std::sqrt(0.5);
  static const Eigen::Quaterniond q_enu_ned(0.0, h, h, 0.0);      // 180 deg about (1, 1, 0)
  static const Eigen::Quaterniond q_frd_flu(0.0, 1.0, 0.0, 0.0);  // 180 deg about x
  return (q_enu_ned * q_ned_frd * q_frd_flu).normalized();
}

}  // namespace

namespace {
// A ULog time (us) in the shared seconds format. A corrupt log's time past the nanosecond
// range (2^63 ns, 292 years) is shown from its microseconds instead of overflowing.
std::string shown_ulog_seconds(std::uint64_t t_us) {
  constexpr auto kMaxUs =
      static_cast<std::uint64_t>(std::numeric_limits<Nanoseconds>::max() / 1000);
  if (t_us <= kMaxUs) return shown_seconds(static_cast<Nanoseconds>(t_us) * 1000);
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.4f", static_cast<double>(t_us) / 1e6);
  return buf;
}
}  // namespace

Trajectory ulog_trajectory(const UlogFile& log, const TrajectoryReadOptions& options) {
  Trajectory out;
  out.path = log.path;
  out.format = TrajectoryFormat::kUlog;
  const UlogTopic* track = nullptr;
  if (!options.topic.empty()) {
    track = first_instance_with_samples(log, options.topic);
  } else {
    track = first_instance_with_samples(log, "vehicle_local_position");
    if (track == nullptr) track = first_instance_with_samples(log, "vehicle_odometry");
  }
  const std::string damage_text = log.damage.empty()
                                      ? ""
                                      : "; the log is damaged at byte " +
                                            std::to_string(log.damage.front().offset) + " (" +
                                            log.damage.front().what + ")";
  if (track == nullptr) {
    std::string names;
    for (const auto& t : log.topics)
      if (t.samples() > 0) names += (names.empty() ? "" : ", ") + t.name;
    throw ConfigError(log.path + ": PX4 ULog has no samples of " +
                      (options.topic.empty()
                           ? std::string("vehicle_local_position or vehicle_odometry")
                           : "topic '" + ulog_escape(options.topic) + "'") +
                      " (topics with samples: " + (names.empty() ? "none" : names) + ")" +
                      damage_text + "; name the position topic with --topic");
  }
  const Triple position = find_triple(*track, "x", "y", "z", "position");
  if (!position.ok())
    throw ConfigError(log.path + ": topic " + track->name +
                      " has no position fields (x, y, z or position[0..2])");
  if (track->timestamp_field < 0)
    throw ConfigError(log.path + ": topic " + track->name + " has no timestamp field");
  const Triple velocity = find_triple(*track, "vx", "vy", "vz", "velocity");
  out.has_velocity = velocity.ok();

  // Attitude: the track's own quaternion, else vehicle_attitude.
  const UlogTopic* attitude = nullptr;
  int q_field = -1;
  if (track->field_index("q[0]") >= 0) {
    attitude = track;
  } else if (const UlogTopic* a = first_instance_with_samples(log, "vehicle_attitude");
             a != nullptr && a->field_index("q[0]") >= 0 && a->timestamp_field >= 0) {
    attitude = a;
  }
  if (attitude != nullptr) q_field = attitude->field_index("q[0]");
  out.has_orientation = attitude != nullptr;
  auto attitude_at = [&](std::size_t sample) {
    Eigen::Quaterniond q(
        attitude->as_double(sample, q_field), attitude->as_double(sample, q_field + 1),
        attitude->as_double(sample, q_field + 2), attitude->as_double(sample, q_field + 3));
    return q;
  };

  std::size_t nan_samples = 0;
  std::size_t not_increasing = 0;
  std::size_t next_attitude = 0;  // first attitude sample with time >= the position time
  for (std::size_t s = 0; s < track->samples(); ++s) {
    const std::uint64_t t_us = track->timestamp_us(s);
    TrajectorySample sample;
    sample.position_m =
        ned_to_enu(track->as_double(s, position.i[0]), track->as_double(s, position.i[1]),
                   track->as_double(s, position.i[2]));
    // A time past 9e15 us (285 years) is corrupt: refused before it is scaled to ns.
    if (!sample.position_m.allFinite() || t_us > 9'000'000'000'000'000ull) {
      ++nan_samples;
      continue;
    }
    sample.t_ns = static_cast<std::int64_t>(t_us) * 1000;
    if (!out.samples.empty() && sample.t_ns <= out.samples.back().t_ns) {
      ++not_increasing;
      continue;
    }
    if (out.has_velocity)
      sample.velocity_mps =
          ned_to_enu(track->as_double(s, velocity.i[0]), track->as_double(s, velocity.i[1]),
                     track->as_double(s, velocity.i[2]));
    if (attitude == track) {
      const Eigen::Quaterniond q = attitude_at(s);
      if (q.norm() > 1e-6 && q.coeffs().allFinite())
        sample.orientation = frd_ned_to_flu_enu(q.normalized());
    } else if (attitude != nullptr) {
      const std::size_t n = attitude->samples();
      while (next_attitude < n && attitude->timestamp_us(next_attitude) < t_us) ++next_attitude;
      Eigen::Quaterniond q;
      if (next_attitude == 0) {
        q = attitude_at(0);
      } else if (next_attitude == n) {
        q = attitude_at(n - 1);
      } else {
        const double t0 = static_cast<double>(attitude->timestamp_us(next_attitude - 1));
        const double t1 = static_cast<double>(attitude->timestamp_us(next_attitude));
        const double f = t1 > t0 ? (static_cast<double>(t_us) - t0) / (t1 - t0) : 0.0;
        const Eigen::Quaterniond a = attitude_at(next_attitude - 1);
        const Eigen::Quaterniond b = attitude_at(next_attitude);
        q = a.norm() > 1e-6 && b.norm() > 1e-6 ? a.normalized().slerp(f, b.normalized()) : a;
      }
      if (q.norm() > 1e-6 && q.coeffs().allFinite())
        sample.orientation = frd_ned_to_flu_enu(q.normalized());
    }
    out.samples.push_back(sample);
  }
  if (out.samples.empty())
    throw ConfigError(log.path + ": topic " + track->name + " has " +
                      std::to_string(track->samples()) +
                      " samples but none with a finite position and timestamp" + damage_text);

  const std::size_t instances = log.topic_instances(track->name).size();
  out.notes.push_back(
      "PX4 ULog: track from " + track->name + " instance " + std::to_string(track->multi_id) +
      " (" + std::to_string(out.samples.size()) + " samples" +
      (instances > 1 ? ", " + std::to_string(instances - 1) + " other instance(s) unused" : "") +
      "), attitude " +
      (attitude == nullptr ? std::string("none")
       : attitude == track ? "from its q"
                           : "from vehicle_attitude (slerped)") +
      "; NED converted to ENU");
  if (!log.dropouts.empty()) {
    long long total = 0;
    const UlogDropout* longest = &log.dropouts.front();
    for (const auto& d : log.dropouts) {
      total += d.duration_ms;
      if (d.duration_ms > longest->duration_ms) longest = &d;
    }
    out.notes.push_back(std::to_string(log.dropouts.size()) + " logging dropout(s), " +
                        std::to_string(total) + " ms in total, longest " +
                        std::to_string(longest->duration_ms) + " ms after file clock " +
                        shown_ulog_seconds(longest->timestamp_us) + " s");
  }
  for (const auto& d : log.damage)
    out.notes.push_back("log damaged at byte " + std::to_string(d.offset) + ": " + d.what +
                        "; the samples before it are used");
  if (log.problem_count > 0)
    out.notes.push_back(std::to_string(log.problem_count) +
                        " log message(s) skipped for bad content (first: " +
                        (log.problems.empty() ? std::string("-") : log.problems.front()) + ")");
  if (nan_samples > 0)
    out.notes.push_back(std::to_string(nan_samples) +
                        " sample(s) without a finite position left out");
  if (not_increasing > 0)
    out.notes.push_back(std::to_string(not_increasing) +
                        " sample(s) whose timestamp does not increase left out");
  return out;
}

}  // namespace kestrel::models
