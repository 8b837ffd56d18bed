#pragma once
// Procedural scenes (`kestrel scene KIND --seed N ...`): the paper's forest (Flightmare,
// density 1/25 trees per m^2) and the four AirSim test worlds (blocks, rings, pillars,
// corridor). The same options and seed give the same Scene, and so the same file bytes
// (executive/base/random.hpp is fully specified; coordinates are rounded to 0.1 mm).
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
  std::string kind = "forest";  // forest | blocks | rings | pillars | corridor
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
