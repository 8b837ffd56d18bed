#pragma once
// Importers for published obstacle assets, read at run time (never copied into the repo):
//
// - URDF (e.g. ../shared/data/env_forest/aerial_gym_trees/tree_N.urdf, 13 cylinders each):
//   every <collision> cylinder / box / sphere of every link, placed by the link tree's
//   joint origins (child = parent * joint origin; rpy as URDF: R = Rz(y) Ry(p) Rx(r)).
//   Mesh collisions are not supported (ConfigError naming file and link).
//   A single file gives that one object at the origin, with start (-6, 0, 1.5) and
//   goal (6, 0, 1.5). A folder of URDF files gives a forest course: tree positions by the
//   forest generator's Poisson process (density, length, width, clear zone as
//   `kestrel scene forest`), tree models used in file order (tree_0, tree_1, ... by
//   number), each with a random yaw.
// - SDF world (e.g. px4_forest.sdf): every <include> whose URI names a tree ("Oak Tree",
//   "Pine Tree") becomes a stand-in vertical cylinder at its <pose> (x y z r p y; roll
//   and pitch ignored: trees stand upright). The Fuel meshes are not available offline, so
//   the stand-ins are stated, not measured: Oak Tree = trunk radius 0.30 m, height 10 m;
//   Pine Tree = trunk radius 0.20 m, height 12 m. Grass patches (flat, ground level) are
//   skipped. The course runs along +x through the mean y of the trees, from 5 m before
//   the first tree to 5 m after the last.
#include <cstdint>
#include <optional>
#include <string>

#include "models/scene/scene.hpp"

namespace kestrel::models {

struct ImportOptions {
  std::uint64_t seed = 1;                // folder import: layout and yaw
  std::optional<double> density_per_m2;  // unset = forest default (1/25)
  std::optional<double> length_m;        // unset = forest default (50)
  std::optional<double> width_m;         // unset = forest default (20)
  double clear_radius_m = 2.0;
  double flight_height_m = 1.5;
};

// Dispatches on the path: a folder (URDF files), *.urdf or *.sdf / *.world.
Scene import_scene(const std::string& path, const ImportOptions& options = {});

// One URDF object's collision shapes, in the URDF's root-link frame.
std::vector<Obstacle> read_urdf(const std::string& path);

// The same from text (`path` names it in messages): what read_urdf and import_scene use
// after reading the file (at most kMaxConfigFileBytes), and what the fuzz targets call.
// The XML reader is iterative (no recursion depth tied to the input) and every number is
// checked (finite, within +-1e6), so any text gives obstacles or a ConfigError.
std::vector<Obstacle> parse_urdf(const std::string& text, const std::string& path);
Scene parse_sdf(const std::string& text, const std::string& path,
                const ImportOptions& options = {});

}  // namespace kestrel::models
