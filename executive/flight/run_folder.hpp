#pragma once
// Reading a run folder back (docs/file-formats.md, "Run folder"): the logger's CSV files,
// by column name, tolerant of a last line cut short by a killed run (it is skipped).
// Used by the pictures, the flight summary and `kestrel eval`.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace kestrel::flight {

struct TrajectorySample {
  double t_s = 0.0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
};

struct HorizonPath {
  double t_s = 0.0;
  std::vector<Eigen::Vector3d> position_m;  // steps 0..N
};

// Each reader skips a last line cut short (a killed run) and, when `notes` is given, adds
// "FILE: last line L is cut (no newline) and does not parse; skipped (the N rows before it
// are used)" to it.

// trajectory.csv: needs columns t_s, px, py, pz, vx, vy, vz. Throws ConfigError naming
// the file (and line) when it is missing or a column is absent.
std::vector<TrajectorySample> read_trajectory_csv(const std::string& path,
                                                  std::vector<std::string>* notes = nullptr);
// horizons.csv (t_s, k, px, py, pz, ...): rows grouped into one path per t_s.
std::vector<HorizonPath> read_horizons_csv(const std::string& path,
                                           std::vector<std::string>* notes = nullptr);

// One row of commands.csv: the command sent, and the MPC status that made it (when the
// row has one; a brake or hold before the first solve has none).
struct CommandRow {
  double t_s = 0.0;
  Eigen::Vector3d accel_mps2 = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
  std::string source;  // mpc | brake | hold
  bool has_status = false;
  int iterations = 0;
  int rounds = 0;
  double solve_ms = 0.0;
  double predicted_clearance_m = 0.0;
  std::string fallback;
  int solver_status = 0;
};

// commands.csv (t_s, ax, ay, az, yaw_rad, source, iterations, rounds, solve_ms,
// predicted_clearance_m, fallback, solver_status), by column name; a last line cut short is
// skipped. Throws ConfigError naming the file and line.
std::vector<CommandRow> read_commands_csv(const std::string& path,
                                          std::vector<std::string>* notes = nullptr);

// The files `kestrel run` and its plugins write into a run folder.
const std::vector<std::string>& run_folder_files();

// Before a run into `dir`: removes the files of run_folder_files() from it, so no file of an
// earlier flight (a topdown.png of another scene) sits beside the new ones. A folder that
// also holds anything else (another file, a subfolder) is refused with a ConfigError naming
// it, unless `force` (then only our files are removed; the others are left). `keep` (the
// --scene file, which may be the folder's own scene.yaml) is never removed. A missing
// folder is fine.
void clear_run_folder(const std::string& dir, bool force, const std::string& keep);

}  // namespace kestrel::flight
