#pragma once
// The flight set-up of `kestrel run`, called by executive/cli/cmd_run.cpp around
// run_schedule():
//
//   kestrel run executive/examples/forest.yaml [--scene FILE | --forest-seed N]
//       [--speed V] [--noise none|stereo] [--out DIR] [--no-pictures]
//
// prepare_flight (before the run): --forest-seed generates the default forest
// (models/scene's procedural generator, the paper's density) into the run folder as
// scene.yaml and flies it; with --scene the scene is checked (exit 2 on a bad file) and
// copied there. Unless --duration is given, the run length becomes 1 s more than the
// collision monitor's default derived timeout (3 x course length / speed + 10 s), so the
// monitor ends a stuck flight as a timeout rather than it hovering for the schedule's whole
// duration. A scene with a goal_arc (the corridor) gets a `goal` task (plugins/goal) when
// the schedule has none: 30 Hz, fed the state estimate, its goal wired to the MPC's `goal`
// input, so the goal moves along the arc ahead of the vehicle (the scene's goal stays the
// reached criterion). --set goal.lead_m=... tunes it.
//
// finish_flight (after the run, its folder written): summary.json gains its `flight`
// section, topdown.png and side.png are drawn, and a short summary is printed. Exit: 0
// reached, 1 collision or timeout, 2 bad input. A run without a scene (not a flight) is
// left alone: prepare_flight returns no FlightRun.
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>

#include "executive/runner.hpp"
#include "models/scene/scene.hpp"

namespace kestrel::flight {

// The flight's own options of `kestrel run`.
struct FlightRunOptions {
  std::optional<std::uint64_t> forest_seed;  // --forest-seed: fly a fresh procedural forest
  bool no_pictures = false;                  // --no-pictures
};

// A flight as prepare_flight resolved it, for finish_flight.
struct FlightRun {
  std::string scene_file;   // what the plugins read
  std::string scene_label;  // for titles
  double speed_mps = 0;
  double vehicle_radius_m = 0.1;
  bool pictures = true;
  models::Scene scene;
};

// Before the run: resolves the scene and speed from the schedule's shared_params and the
// command-line overrides, and adjusts `schedule` and `options` as described above.
// std::nullopt when the run is not a flight (neither a scene nor --forest-seed). Throws
// ConfigError (exit 2) on a bad scene, both --scene and --forest-seed, or no speed > 0.
std::optional<FlightRun> prepare_flight(const FlightRunOptions& flight_options, Schedule& schedule,
                                        RunOptions& options);

// After the run (run with print_table off): makes the flight's outcome the run's (a run
// whose duration ran out, "completed" exit 0, is a "timeout", exit 1) in `run` and
// summary.json, prints the run report (format_run_report) on `report` unless it is null,
// then the flight section, pictures and summary line; returns the exit code. A run that
// wrote no folder keeps its own outcome.
int finish_flight(const FlightRun& flight, RunResult& run, std::FILE* report);

}  // namespace kestrel::flight
