#include "models/trajectory/trajectory_export.hpp"

#include <cstdio>
#include <cstdlib>

#include "executive/base/error.hpp"

namespace kestrel::models {
namespace {

// Integer nanoseconds as exact decimal seconds: 1403715524000000000 -> "1403715524.000000000".
std::string seconds(std::int64_t t_ns) {
  char buf[40];
  const bool negative = t_ns < 0;
  const unsigned long long magnitude = negative ? 0ull - static_cast<unsigned long long>(t_ns)
                                                : static_cast<unsigned long long>(t_ns);
  std::snprintf(buf, sizeof buf, "%s%llu.%09llu", negative ? "-" : "", magnitude / 1000000000ull,
                magnitude % 1000000000ull);
  return buf;
}

std::string number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

std::string format_trajectory(const Trajectory& t, TrajectoryFormat format) {
  std::string out;
  // Velocity columns only when every sample has a finite velocity (the readers refuse NaN).
  bool velocity = t.has_velocity;
  for (const auto& s : t.samples) velocity = velocity && s.velocity_mps.allFinite();
  switch (format) {
    case TrajectoryFormat::kTum: out = "# timestamp tx ty tz qx qy qz qw\n"; break;
    case TrajectoryFormat::kEuroc:
      out =
          "#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],"
          "q_RS_z []";
      out += velocity ? ",v_RS_R_x [m s^-1],v_RS_R_y [m s^-1],v_RS_R_z [m s^-1]\n" : "\n";
      break;
    case TrajectoryFormat::kKestrel:
      out = velocity ? "t_s,px,py,pz,qw,qx,qy,qz,vx,vy,vz\n" : "t_s,px,py,pz,qw,qx,qy,qz\n";
      break;
    default:
      throw ConfigError(std::string("export: cannot write format '") +
                        trajectory_format_name(format) + "' (tum, euroc or csv)");
  }
  for (const auto& s : t.samples) {
    const Eigen::Quaterniond& q = s.orientation;
    const auto& p = s.position_m;
    if (format == TrajectoryFormat::kTum) {
      out += seconds(s.t_ns) + " " + number(p.x()) + " " + number(p.y()) + " " + number(p.z()) +
             " " + number(q.x()) + " " + number(q.y()) + " " + number(q.z()) + " " + number(q.w()) +
             "\n";
      continue;
    }
    const char* sep = ",";
    out += (format == TrajectoryFormat::kEuroc ? std::to_string(s.t_ns) : seconds(s.t_ns)) + sep +
           number(p.x()) + sep + number(p.y()) + sep + number(p.z()) + sep + number(q.w()) + sep +
           number(q.x()) + sep + number(q.y()) + sep + number(q.z());
    if (velocity)
      out += std::string(sep) + number(s.velocity_mps.x()) + sep + number(s.velocity_mps.y()) +
             sep + number(s.velocity_mps.z());
    out += "\n";
  }
  return out;
}

}  // namespace kestrel::models
