#pragma once
// Trajectory files: the vehicle's logged poses, read for `kestrel verify`.
//
// Three formats (docs/file-formats.md, "Trajectory formats"):
//   kestrel  our run folder's trajectory.csv: a header naming the columns
//            (t_s,px,py,pz,qw,qx,qy,qz,vx,vy,vz,ax,ay,az); columns are found by name, so
//            their order and extra columns do not matter; t_s, px, py, pz are required.
//   tum      "timestamp tx ty tz qx qy qz qw" (seconds, quaternion w LAST), '#' comments,
//            spaces or tabs; extra trailing columns are ignored with a note.
//   euroc    EuRoC ground-truth CSV: "timestamp [ns], p x y z, q w x y z, ..." (quaternion
//            w FIRST); columns after the quaternion are ignored (velocity is taken when the
//            file is a state_groundtruth_estimate0 CSV with >= 11 columns).
//   ulog     PX4 ULog (.ulg), recognised by its magic bytes: models/trajectory/trajectory_ulog.hpp.
//
// Every malformed row is an error that names the file, the line and the reason
// ("traj.txt:41: column 3 (tz): not a number (got 'abc')"), as are NaN/inf values and a
// time that does not increase. Errors are ConfigError (the command line exits 2).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace kestrel::models {

enum class TrajectoryFormat { kAuto, kKestrel, kTum, kEuroc, kUlog };

// For files that hold many streams (ULog): which topic is the track (empty: the default).
struct TrajectoryReadOptions {
  std::string topic;
  // The file is a run folder's trajectory.csv, whose writer (the logger) ends every line:
  // a last line without its newline is then cut by a killed run and skipped with a note
  // even when it parses (a cut inside the last number still parses). Otherwise only a
  // cut last line that does not parse is skipped (a hand-written file may lack the final
  // newline).
  bool run_folder_file = false;
};

struct TrajectorySample {
  // Time as written in the file, in integer nanoseconds (EuRoC stamps exactly; TUM and
  // kestrel seconds rounded to the nearest ns via long double, so epoch seconds such as
  // 1.4e9 keep sub-microsecond precision).
  std::int64_t t_ns = 0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // body -> world, unit
  // NaN when the file carries no velocity.
  Eigen::Vector3d velocity_mps =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
};

struct Trajectory {
  std::string path;  // for messages
  TrajectoryFormat format = TrajectoryFormat::kAuto;
  std::vector<TrajectorySample> samples;  // strictly increasing t_ns
  bool has_orientation = false;
  bool has_velocity = false;
  // Things the reader accepted but the user should know ("extra columns ignored").
  std::vector<std::string> notes;

  double duration_s() const {
    return samples.size() < 2
               ? 0.0
               : 1e-9 * static_cast<double>(samples.back().t_ns - samples.front().t_ns);
  }
  // Length of the polyline through the positions.
  double path_length_m() const;
};

// Reads a trajectory file; kAuto detects the format from the content (see
// detect_trajectory_format). Throws ConfigError.
Trajectory load_trajectory(const std::string& path,
                           TrajectoryFormat format = TrajectoryFormat::kAuto,
                           const TrajectoryReadOptions& options = {});
// Parses trajectory text; `path` is used in messages only.
Trajectory parse_trajectory(const std::string& text, const std::string& path,
                            TrajectoryFormat format = TrajectoryFormat::kAuto,
                            const TrajectoryReadOptions& options = {});

// Detection, from the first non-blank line that is not a plain '#' comment:
//   a header containing "t_s" and commas        -> kestrel
//   '#timestamp...' with commas, or comma-separated rows whose first field is an
//   integer                                      -> euroc
//   whitespace-separated numeric rows            -> tum
// Throws ConfigError when none fits (naming the line).
TrajectoryFormat detect_trajectory_format(const std::string& text, const std::string& path);

// "auto" | "kestrel" | "tum" | "euroc" | "ulog"; throws ConfigError on anything else.
TrajectoryFormat trajectory_format_from_name(const std::string& name);
const char* trajectory_format_name(TrajectoryFormat format);

}  // namespace kestrel::models
