#include "models/trajectory/trajectory_align.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <vector>

#include "executive/base/error.hpp"
#include "executive/base/time_format.hpp"
#include "models/ulog/ulog.hpp"

namespace kestrel::models {
namespace {

std::string number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

Eigen::Vector3d ned_to_enu(const Eigen::Vector3d& v) { return {v.y(), v.x(), -v.z()}; }

}  // namespace

TrajectoryFrame trajectory_frame_from_name(const std::string& name) {
  if (name == "enu") return TrajectoryFrame::kEnu;
  if (name == "ned") return TrajectoryFrame::kNed;
  throw ConfigError("--frame: must be enu or ned (got '" + ulog_escape(name) + "')");
}

void parse_transform(const std::string& text, TrajectoryAlignment& alignment) {
  std::vector<double> values;
  std::size_t start = 0;
  while (start <= text.size()) {
    auto comma = text.find(',', start);
    if (comma == std::string::npos) comma = text.size();
    const std::string field = text.substr(start, comma - start);
    double v = 0.0;
    const char* begin = field.data();
    if (!field.empty() && *begin == '+') ++begin;
    const auto [ptr, ec] = std::from_chars(begin, field.data() + field.size(), v);
    if (field.empty() || ec != std::errc() || ptr != field.data() + field.size() ||
        !std::isfinite(v))
      throw ConfigError("--transform: value " + std::to_string(values.size() + 1) +
                        " is not a finite number (got '" + ulog_escape(field) + "')");
    values.push_back(v);
    start = comma + 1;
  }
  if (values.size() != 4 && values.size() != 7)
    throw ConfigError("--transform: expected 'x,y,z,yaw_deg' or 'x,y,z,qw,qx,qy,qz' (got " +
                      std::to_string(values.size()) + " values)");
  alignment.translation_m = {values[0], values[1], values[2]};
  if (values.size() == 4) {
    alignment.rotation = Eigen::AngleAxisd(values[3] * M_PI / 180.0, Eigen::Vector3d::UnitZ());
    return;
  }
  Eigen::Quaterniond q(values[3], values[4], values[5], values[6]);
  if (!(q.norm() > 1e-6))
    throw ConfigError("--transform: the quaternion has zero norm (got " + number(q.norm()) + ")");
  alignment.rotation = q.normalized();
}

void align_trajectory(Trajectory& t, const TrajectoryAlignment& a) {
  if (a.frame == TrajectoryFrame::kNed) {
    if (t.format == TrajectoryFormat::kUlog)
      throw ConfigError(t.path +
                        ": --frame ned: a PX4 ULog is NED and its reader already converts it to "
                        "ENU; leave --frame out");
    const double h = std::sqrt(0.5);
    const Eigen::Quaterniond q_enu_ned(0.0, h, h, 0.0);
    const Eigen::Quaterniond q_frd_flu(0.0, 1.0, 0.0, 0.0);
    for (auto& s : t.samples) {
      s.position_m = ned_to_enu(s.position_m);
      s.velocity_mps = ned_to_enu(s.velocity_mps);
      s.orientation = (q_enu_ned * s.orientation * q_frd_flu).normalized();
    }
    t.notes.push_back("--frame ned: positions NED -> ENU, body FRD -> FLU");
  }
  const bool moved = !a.translation_m.isZero(0.0) ||
                     !a.rotation.coeffs().isApprox(Eigen::Quaterniond::Identity().coeffs(), 0.0);
  if (moved) {
    for (auto& s : t.samples) {
      s.position_m = a.rotation * s.position_m + a.translation_m;
      s.velocity_mps = a.rotation * s.velocity_mps;
      s.orientation = (a.rotation * s.orientation).normalized();
    }
    const Eigen::AngleAxisd turn(a.rotation);
    t.notes.push_back("--transform: rotated " + number(turn.angle() * 180.0 / M_PI) +
                      " deg about (" + number(turn.axis().x()) + ", " + number(turn.axis().y()) +
                      ", " + number(turn.axis().z()) + "), then moved by (" +
                      number(a.translation_m.x()) + ", " + number(a.translation_m.y()) + ", " +
                      number(a.translation_m.z()) + ") m");
  }
  if (a.t_start_s || a.t_end_s) {
    const double lo = a.t_start_s.value_or(-INFINITY);
    const double hi = a.t_end_s.value_or(INFINITY);
    if (!(lo <= hi))
      throw ConfigError("--t-start " + number(lo) + " s is after --t-end " + number(hi) + " s");
    const std::int64_t first = t.samples.front().t_ns;
    const std::size_t before = t.samples.size();
    std::vector<TrajectorySample> kept;
    for (const auto& s : t.samples) {
      const double rel = static_cast<double>(s.t_ns - first) / 1e9;
      if (rel >= lo && rel <= hi) kept.push_back(s);
    }
    if (kept.empty())
      throw ConfigError(t.path + ": no samples between --t-start " + number(lo) +
                        " s and --t-end " + number(hi) + " s (the track lasts " +
                        number(t.duration_s()) + " s)");
    t.samples = std::move(kept);
    const std::string clock = shown_seconds(t.samples.front().t_ns);
    t.notes.push_back("time window [" + number(lo) + ", " + number(hi) +
                      "] s since the file's first sample: " + std::to_string(t.samples.size()) +
                      " of " + std::to_string(before) +
                      " samples; times below count from file clock " + clock + " s");
  }
}

}  // namespace kestrel::models
