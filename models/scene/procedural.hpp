#pragma once
// Procedural scenes (`kestrel scene KIND --seed N ...`): the paper's forest (Flightmare,
// density 1/25 trees per m^2), the four AirSim test worlds (blocks, rings, pillars,
// corridor) and the hard worlds (wall, canopy, dead_end, overhang; docs/results.md
// "Hard worlds"): traps for a mapless planner, each with a physically possible way
// through except dead_end's pocket (which has a way around). The same options and seed give the
// same Scene, and so the same file bytes (executive/base/random.hpp is fully specified; coordinates
// are rounded to 0.1 mm).
//
// Every course starts at `start` = (0, 0, flight_height) heading +x; the goal is
// `length_m` ahead (along +x, or along the arc for `corridor`). No obstacle comes closer
// than `clear_radius_m` to the start or the goal point (surface distance, 3D; for
// forest trunks that is the horizontal distance to the trunk surface).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "models/scene/scene.hpp"

namespace kestrel::models {

struct ProceduralOptions {
  std::string kind = "forest";  // forest | blocks | rings | pillars | corridor | wall | canopy
                                // | dead_end | overhang
  std::uint64_t seed = 1;
  // Unset = the kind's default (see kind_defaults()).
  std::optional<double> density_per_m2;  // obstacles per square metre of the course area
  std::optional<double> length_m;        // start -> goal (arc length for corridor)
  std::optional<double> width_m;         // course width (y extent; corridor: wall to wall)
  std::optional<double> radius_min_m;    // obstacle radius range (trunks, pillars, ...)
  std::optional<double> radius_max_m;
  bool branches = false;         // forest: add branches as capsules
  double clear_radius_m = 2.0;   // free zone around start and goal
  double flight_height_m = 1.5;  // z of start and goal
  // wall: `walls` walls across the whole scene width, each with a square window of edge
  // window_size_m, centre window_height_m above ground and +-window_offset_m (side drawn
  // per wall from the seed) off the start-goal line; gap = a full-height slit of that width.
  int walls = 1;
  double window_size_m = 1.6;
  double window_height_m = 1.5;
  double window_offset_m = 0.6;
  bool gap = false;
  // canopy: mean branches per tree (Poisson), horizontal-ish cylinders at 0.5..4 m height.
  double branches_per_tree = 6.0;
};

// The defaults of one kind, filled in (density, length, width, radius range).
ProceduralOptions kind_defaults(const ProceduralOptions& options);
// Known kinds, for help texts.
const std::vector<std::string>& procedural_kinds();

// Generates the scene. Throws ConfigError for an unknown kind or bad options
// (radius_min > radius_max, non-positive sizes, ...).
Scene generate_scene(const ProceduralOptions& options);

// Area (m^2) over which a kind places its Poisson obstacles, for tests of the density.
double placement_area_m2(const ProceduralOptions& options);

}  // namespace kestrel::models
