#include "models/trajectory/trajectory.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string_view>

#include "executive/base/error.hpp"
#include "executive/base/input_limits.hpp"
#include "models/trajectory/trajectory_ulog.hpp"

namespace kestrel::models {
namespace {

// One row of a text file, split into fields.
struct Row {
  int line = 0;
  std::vector<std::string_view> fields;
};

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r\n");
  return s.substr(first, last - first + 1);
}

std::vector<std::string_view> split_whitespace(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < s.size() && s[i] != ' ' && s[i] != '\t') ++i;
    if (i > start) out.push_back(s.substr(start, i - start));
  }
  return out;
}

std::vector<std::string_view> split_commas(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  for (;;) {
    const auto comma = s.find(',', start);
    out.push_back(trim(
        s.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

// Calls f(line_number, trimmed_line) for every line of the text.
template <typename F>
void for_each_line(const std::string& text, F&& f) {
  std::string_view rest(text);
  int line = 0;
  while (!rest.empty()) {
    ++line;
    const auto nl = rest.find('\n');
    const std::string_view raw = rest.substr(0, nl);
    rest = nl == std::string_view::npos ? std::string_view{} : rest.substr(nl + 1);
    if (!f(line, trim(raw))) return;
  }
}

[[noreturn]] void fail_at(const std::string& path, int line, const std::string& message) {
  throw ConfigError(path + ":" + std::to_string(line) + ": " + message);
}

std::string quoted(std::string_view s) { return "'" + ulog_escape(s.substr(0, 40)) + "'"; }

// A finite double, or an error naming the line and the column.
double parse_value(std::string_view field, const std::string& path, int line,
                   const std::string& column) {
  double value = 0.0;
  const char* begin = field.data();
  const char* end = field.data() + field.size();
  if (!field.empty() && *begin == '+') ++begin;
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (field.empty() || ec != std::errc() || ptr != end)
    fail_at(path, line, "column " + column + ": not a number (got " + quoted(field) + ")");
  if (!std::isfinite(value))
    fail_at(path, line,
            "column " + column + ": must be a finite number (got " + quoted(field) + ")");
  // Positions, velocities and quaternion parts alike: FCL and libccd misbehave on huge
  // coordinates (1e20 gives a false contact, 1e155 an assertion).
  if (!within(value, kMaxCoordinateM))
    fail_at(path, line, "column " + column + ": must be within +-1e6 (got " + quoted(field) + ")");
  return value;
}

// Seconds -> integer nanoseconds through long double (64-bit mantissa: epoch seconds keep
// sub-nanosecond resolution before the rounding).
std::int64_t parse_seconds_as_ns(std::string_view field, const std::string& path, int line,
                                 const std::string& column) {
  const std::string text(field);
  char* end = nullptr;
  const long double seconds = text.empty() ? 0.0L : std::strtold(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size())
    fail_at(path, line, "column " + column + ": not a time in seconds (got " + quoted(field) + ")");
  if (!std::isfinite(seconds) || std::fabs(seconds) > 9.0e9L)
    fail_at(
        path, line,
        "column " + column + ": time must be finite and below 9e9 s (got " + quoted(field) + ")");
  return static_cast<std::int64_t>(std::llroundl(seconds * 1.0e9L));
}

std::int64_t parse_nanoseconds(std::string_view field, const std::string& path, int line,
                               const std::string& column) {
  std::int64_t value = 0;
  const auto [ptr, ec] = std::from_chars(field.data(), field.data() + field.size(), value);
  if (field.empty() || ec != std::errc() || ptr != field.data() + field.size())
    fail_at(path, line,
            "column " + column + ": not an integer timestamp in ns (got " + quoted(field) + ")");
  return value;
}

Eigen::Quaterniond unit_quaternion(double w, double x, double y, double z, const std::string& path,
                                   int line) {
  Eigen::Quaterniond q(w, x, y, z);
  const double norm = q.norm();
  if (!(norm > 1e-6))
    fail_at(path, line, "quaternion has zero norm (" + std::to_string(norm) + ")");
  q.coeffs() /= norm;
  return q;
}

void append_checked(Trajectory& trajectory, const TrajectorySample& sample, int line,
                    int& previous_line) {
  if (!trajectory.samples.empty() && sample.t_ns <= trajectory.samples.back().t_ns) {
    std::ostringstream message;
    message.precision(15);
    message << "time " << 1e-9 * static_cast<double>(sample.t_ns) << " s does not increase (line "
            << previous_line << " has "
            << 1e-9 * static_cast<double>(trajectory.samples.back().t_ns) << " s)";
    fail_at(trajectory.path, line, message.str());
  }
  std::int64_t span_ns = 0;
  if (!trajectory.samples.empty() &&
      (__builtin_sub_overflow(sample.t_ns, trajectory.samples.front().t_ns, &span_ns) ||
       static_cast<double>(span_ns) > kMaxSpanS * 1e9))
    fail_at(trajectory.path, line,
            "the trajectory spans more than 1e7 s from its first sample (refused: times are "
            "integer ns)");
  if (trajectory.samples.size() >= kMaxItems)
    fail_at(trajectory.path, line, "more than " + std::to_string(kMaxItems) + " samples");
  trajectory.samples.push_back(sample);
  previous_line = line;
}

bool is_comment(std::string_view line) { return line.empty() || line.front() == '#'; }

// ---- kestrel trajectory.csv ---------------------------------------------------------
void parse_kestrel_row(const std::vector<std::string_view>& fields,
                       const std::vector<std::string>& names, int header_line, int col_t,
                       const int col_p[3], const int col_q[4], const int col_v[3], int line,
                       Trajectory& out, int& previous_line) {
  if (fields.size() != names.size())
    fail_at(out.path, line,
            "expected " + std::to_string(names.size()) +
                " comma-separated values as in the header (line " + std::to_string(header_line) +
                "), got " + std::to_string(fields.size()));
  TrajectorySample sample;
  sample.t_ns = parse_seconds_as_ns(fields[col_t], out.path, line, "t_s");
  for (int i = 0; i < 3; ++i)
    sample.position_m[i] = parse_value(fields[col_p[i]], out.path, line, names[col_p[i]]);
  if (out.has_orientation) {
    double q[4];
    for (int i = 0; i < 4; ++i)
      q[i] = parse_value(fields[col_q[i]], out.path, line, names[col_q[i]]);
    sample.orientation = unit_quaternion(q[0], q[1], q[2], q[3], out.path, line);
  }
  if (out.has_velocity)
    for (int i = 0; i < 3; ++i)
      sample.velocity_mps[i] = parse_value(fields[col_v[i]], out.path, line, names[col_v[i]]);
  append_checked(out, sample, line, previous_line);
}

void parse_kestrel(const std::string& text, Trajectory& out, bool run_folder_file) {
  std::vector<std::string> names;
  int header_line = 0;
  int col_t = -1;
  int col_p[3] = {-1, -1, -1};
  int col_q[4] = {-1, -1, -1, -1};  // w x y z
  int col_v[3] = {-1, -1, -1};
  int previous_line = 0;
  // A killed run leaves at most one cut line at the end, without its newline: skipped
  // (with a note) when it does not parse, as docs/file-formats.md ("Run folder") says.
  const int cut_line = !text.empty() && text.back() != '\n'
                           ? 1 + static_cast<int>(std::count(text.begin(), text.end(), '\n'))
                           : 0;
  for_each_line(text, [&](int line, std::string_view s) {
    if (is_comment(s)) return true;
    const auto fields = split_commas(s);
    if (line == cut_line && !names.empty()) {
      if (run_folder_file) {
        out.notes.push_back("last line " + std::to_string(line) +
                            " is cut (no newline: a killed run); skipped (the " +
                            std::to_string(out.samples.size()) + " rows before it are used)");
        return true;
      }
      try {
        parse_kestrel_row(fields, names, header_line, col_t, col_p, col_q, col_v, line, out,
                          previous_line);
      } catch (const ConfigError&) {
        out.notes.push_back("last line " + std::to_string(line) +
                            " is cut (no newline) and does not parse; skipped");
      }
      return true;
    }
    if (names.empty()) {
      header_line = line;
      for (const auto& f : fields) names.emplace_back(f);
      auto find = [&](const char* name) {
        for (std::size_t i = 0; i < names.size(); ++i)
          if (names[i] == name) return static_cast<int>(i);
        return -1;
      };
      col_t = find("t_s");
      const char* p_names[3] = {"px", "py", "pz"};
      const char* q_names[4] = {"qw", "qx", "qy", "qz"};
      const char* v_names[3] = {"vx", "vy", "vz"};
      for (int i = 0; i < 3; ++i) col_p[i] = find(p_names[i]);
      for (int i = 0; i < 4; ++i) col_q[i] = find(q_names[i]);
      for (int i = 0; i < 3; ++i) col_v[i] = find(v_names[i]);
      if (col_t < 0) fail_at(out.path, line, "header has no 't_s' column (got " + quoted(s) + ")");
      for (int i = 0; i < 3; ++i)
        if (col_p[i] < 0)
          fail_at(out.path, line, std::string("header has no '") + p_names[i] + "' column");
      out.has_orientation = col_q[0] >= 0 && col_q[1] >= 0 && col_q[2] >= 0 && col_q[3] >= 0;
      out.has_velocity = col_v[0] >= 0 && col_v[1] >= 0 && col_v[2] >= 0;
      return true;
    }
    parse_kestrel_row(fields, names, header_line, col_t, col_p, col_q, col_v, line, out,
                      previous_line);
    return true;
  });
  if (names.empty())
    throw ConfigError(out.path + ": empty file (expected a header 't_s,px,py,pz,...')");
}

// ---- TUM -----------------------------------------------------------------------------
void parse_tum(const std::string& text, Trajectory& out) {
  static const char* names[8] = {"1 (timestamp)", "2 (tx)", "3 (ty)", "4 (tz)",
                                 "5 (qx)",        "6 (qy)", "7 (qz)", "8 (qw)"};
  int previous_line = 0;
  int rows_with_extra = 0;
  int first_extra_line = 0;
  std::size_t extra_columns = 0;
  for_each_line(text, [&](int line, std::string_view s) {
    if (is_comment(s)) return true;
    const auto fields = split_whitespace(s);
    if (fields.size() < 8)
      fail_at(out.path, line,
              "expected 8 values 'timestamp tx ty tz qx qy qz qw', got " +
                  std::to_string(fields.size()));
    if (fields.size() > 8) {
      if (rows_with_extra++ == 0) first_extra_line = line;
      extra_columns = std::max(extra_columns, fields.size() - 8);
    }
    TrajectorySample sample;
    sample.t_ns = parse_seconds_as_ns(fields[0], out.path, line, names[0]);
    for (int i = 0; i < 3; ++i)
      sample.position_m[i] = parse_value(fields[1 + i], out.path, line, names[1 + i]);
    double q[4];  // x y z w
    for (int i = 0; i < 4; ++i) q[i] = parse_value(fields[4 + i], out.path, line, names[4 + i]);
    sample.orientation = unit_quaternion(q[3], q[0], q[1], q[2], out.path, line);
    append_checked(out, sample, line, previous_line);
    return true;
  });
  out.has_orientation = true;
  if (rows_with_extra > 0)
    out.notes.push_back(std::to_string(rows_with_extra) + " rows have up to " +
                        std::to_string(extra_columns) + " columns after qw (first at line " +
                        std::to_string(first_extra_line) + "); ignored");
}

// ---- EuRoC ground-truth CSV ----------------------------------------------------------
void parse_euroc(const std::string& text, Trajectory& out) {
  static const char* names[11] = {"1 (timestamp ns)", "2 (p_x)",  "3 (p_y)", "4 (p_z)",
                                  "5 (q_w)",          "6 (q_x)",  "7 (q_y)", "8 (q_z)",
                                  "9 (v_x)",          "10 (v_y)", "11 (v_z)"};
  int previous_line = 0;
  std::size_t columns = 0;
  int columns_line = 0;
  for_each_line(text, [&](int line, std::string_view s) {
    if (is_comment(s)) return true;
    const auto fields = split_commas(s);
    if (fields.size() < 8)
      fail_at(out.path, line,
              "expected at least 8 comma-separated values 'timestamp_ns, px, py, pz, qw, qx, qy, "
              "qz', got " +
                  std::to_string(fields.size()));
    if (columns == 0) {
      columns = fields.size();
      columns_line = line;
      out.has_velocity = columns >= 11;
    } else if (fields.size() != columns) {
      fail_at(out.path, line,
              "expected " + std::to_string(columns) + " values as on line " +
                  std::to_string(columns_line) + ", got " + std::to_string(fields.size()));
    }
    TrajectorySample sample;
    sample.t_ns = parse_nanoseconds(fields[0], out.path, line, names[0]);
    for (int i = 0; i < 3; ++i)
      sample.position_m[i] = parse_value(fields[1 + i], out.path, line, names[1 + i]);
    double q[4];  // w x y z
    for (int i = 0; i < 4; ++i) q[i] = parse_value(fields[4 + i], out.path, line, names[4 + i]);
    sample.orientation = unit_quaternion(q[0], q[1], q[2], q[3], out.path, line);
    if (out.has_velocity)
      for (int i = 0; i < 3; ++i)
        sample.velocity_mps[i] = parse_value(fields[8 + i], out.path, line, names[8 + i]);
    append_checked(out, sample, line, previous_line);
    return true;
  });
  out.has_orientation = true;
  if (columns > (out.has_velocity ? 11u : 8u))
    out.notes.push_back("columns " + std::to_string(out.has_velocity ? 12 : 9) + ".." +
                        std::to_string(columns) + " (biases) ignored");
}

}  // namespace

double Trajectory::path_length_m() const {
  double length = 0.0;
  for (std::size_t i = 1; i < samples.size(); ++i)
    length += (samples[i].position_m - samples[i - 1].position_m).norm();
  return length;
}

TrajectoryFormat detect_trajectory_format(const std::string& text, const std::string& path) {
  if (is_ulog(text)) return TrajectoryFormat::kUlog;
  TrajectoryFormat format = TrajectoryFormat::kAuto;
  int first_line = 0;
  std::string first;
  for_each_line(text, [&](int line, std::string_view s) {
    if (s.empty()) return true;
    if (s.front() == '#') {
      // EuRoC's header is a comment: "#timestamp [ns],p_RS_R_x [m],..." (or "#timestamp,...").
      if (s.find(',') != std::string_view::npos && s.find("timestamp") != std::string_view::npos) {
        format = TrajectoryFormat::kEuroc;
        return false;
      }
      return true;
    }
    first_line = line;
    first = std::string(s);
    if (s.find(',') != std::string_view::npos) {
      const auto fields = split_commas(s);
      bool has_t_s = false;
      for (const auto& f : fields) has_t_s = has_t_s || f == "t_s";
      if (has_t_s) {
        format = TrajectoryFormat::kKestrel;
      } else {
        std::int64_t ns = 0;
        const auto [ptr, ec] =
            std::from_chars(fields[0].data(), fields[0].data() + fields[0].size(), ns);
        if (ec == std::errc() && ptr == fields[0].data() + fields[0].size())
          format = TrajectoryFormat::kEuroc;
      }
    } else {
      double value = 0.0;
      const auto fields = split_whitespace(s);
      const auto [ptr, ec] =
          std::from_chars(fields[0].data(), fields[0].data() + fields[0].size(), value);
      if (ec == std::errc() && ptr == fields[0].data() + fields[0].size())
        format = TrajectoryFormat::kTum;
    }
    return false;
  });
  if (format != TrajectoryFormat::kAuto) return format;
  if (first_line == 0) throw ConfigError(path + ": no trajectory rows (empty or only comments)");
  fail_at(path, first_line,
          "cannot tell the trajectory format (expected a kestrel header 't_s,px,...', TUM "
          "'timestamp tx ty tz qx qy qz "
          "qw' or EuRoC 'timestamp_ns,px,py,pz,qw,qx,qy,qz'; got " +
              quoted(first) + "); use --format");
}

Trajectory parse_trajectory(const std::string& text, const std::string& path,
                            TrajectoryFormat format, const TrajectoryReadOptions& options) {
  Trajectory out;
  out.path = path;
  out.format = format == TrajectoryFormat::kAuto ? detect_trajectory_format(text, path) : format;
  switch (out.format) {
    case TrajectoryFormat::kKestrel: parse_kestrel(text, out, options.run_folder_file); break;
    case TrajectoryFormat::kTum: parse_tum(text, out); break;
    case TrajectoryFormat::kEuroc: parse_euroc(text, out); break;
    case TrajectoryFormat::kUlog: return ulog_trajectory(parse_ulog(text, path), {});
    case TrajectoryFormat::kAuto: break;
  }
  if (out.samples.empty()) throw ConfigError(path + ": no trajectory rows");
  return out;
}

Trajectory load_trajectory(const std::string& path, TrajectoryFormat format,
                           const TrajectoryReadOptions& options) {
  const std::string text = read_file_limited(path, kMaxTrajectoryFileBytes, "trajectory file");
  if (format == TrajectoryFormat::kUlog || (format == TrajectoryFormat::kAuto && is_ulog(text)))
    return ulog_trajectory(parse_ulog(text, path), options);
  return parse_trajectory(text, path, format, options);
}

TrajectoryFormat trajectory_format_from_name(const std::string& name) {
  if (name == "auto") return TrajectoryFormat::kAuto;
  if (name == "kestrel") return TrajectoryFormat::kKestrel;
  if (name == "tum") return TrajectoryFormat::kTum;
  if (name == "euroc") return TrajectoryFormat::kEuroc;
  if (name == "ulog") return TrajectoryFormat::kUlog;
  throw ConfigError("--format: must be auto, kestrel, tum, euroc or ulog (got '" +
                    ulog_escape(name) + "')");
}

const char* trajectory_format_name(TrajectoryFormat format) {
  switch (format) {
    case TrajectoryFormat::kAuto: return "auto";
    case TrajectoryFormat::kKestrel: return "kestrel";
    case TrajectoryFormat::kTum: return "tum";
    case TrajectoryFormat::kEuroc: return "euroc";
    case TrajectoryFormat::kUlog: return "ulog";
  }
  return "?";
}

}  // namespace kestrel::models
