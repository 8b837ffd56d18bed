// `kestrel scene`: writes procedural scenes, imports published assets, checks a file.
//
//   kestrel scene forest --seed 7 [--density D] [--length L] [--width W]
//                        [--radius-min R --radius-max R] [--branches] -o forest.yaml
//   kestrel scene blocks|rings|pillars|corridor --seed N ... -o FILE
//   kestrel scene wall --seed N [--walls K] [--window-size S] [--window-height H]
//                      [--window-offset Y] [--gap] -o FILE
//   kestrel scene canopy --seed N [--density D] [--branch-count B] -o FILE
//   kestrel scene dead_end|overhang --seed N ... -o FILE
//   kestrel scene import ../shared/data/env_forest/aerial_gym_trees -o trees.yaml
//   kestrel scene import ../shared/data/env_forest/px4_forest.sdf -o px4.yaml
//   kestrel scene check FILE
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "executive/base/error.hpp"
#include "executive/cli/commands.hpp"
#include "models/scene/import.hpp"
#include "models/scene/procedural.hpp"
#include "models/scene/scene.hpp"

namespace kestrel::cli {
namespace {

struct SceneArgs {
  std::string kind;
  std::string source;  // import: URDF file / folder or SDF world
  std::string out;
  std::uint64_t seed = 1;
  std::optional<double> density, length, width, radius_min, radius_max;
  double clear_radius = 2.0;
  bool branches = false;
  models::ProceduralOptions hard;  // the hard worlds' options (walls, window, branches)
};

// A scene without start and goal is one for `kestrel verify` only: said, not refused.
void print_summary(const models::Scene& s, const std::string& path) {
  int counts[5] = {0, 0, 0, 0, 0};
  for (const auto& o : s.obstacles) ++counts[o.shape.index()];
  std::printf("%s: %zu obstacles (%d cylinders, %d boxes, %d spheres, %d capsules, %d meshes); ",
              path.c_str(), s.obstacles.size(), counts[0], counts[1], counts[2], counts[3],
              counts[4]);
  if (s.has_start && s.has_goal) {
    std::printf("start (%g, %g, %g), goal (%g, %g, %g), %.1f m apart\n", s.start.x(), s.start.y(),
                s.start.z(), s.goal.x(), s.goal.y(), s.goal.z(), (s.goal - s.start).norm());
  } else if (s.has_start) {
    std::printf("start (%g, %g, %g); verify-only: no goal\n", s.start.x(), s.start.y(),
                s.start.z());
  } else if (s.has_goal) {
    std::printf("goal (%g, %g, %g); verify-only: no start\n", s.goal.x(), s.goal.y(), s.goal.z());
  } else {
    std::printf("verify-only: no start/goal\n");
  }
}

int run_scene(const SceneArgs& a) {
  if (a.kind == "check") {
    if (a.source.empty()) throw ConfigError("kestrel scene check: give the scene file");
    print_summary(models::load_scene(a.source, models::SceneUse::kVerify), a.source);
    return 0;
  }
  if (a.out.empty()) throw ConfigError("kestrel scene " + a.kind + ": -o FILE is required");
  models::Scene scene;
  if (a.kind == "import") {
    if (a.source.empty())
      throw ConfigError("kestrel scene import: give a URDF file or folder, or an SDF world");
    models::ImportOptions io;
    io.seed = a.seed;
    io.density_per_m2 = a.density;
    io.length_m = a.length;
    io.width_m = a.width;
    io.clear_radius_m = a.clear_radius;
    scene = models::import_scene(a.source, io);
  } else {
    if (!a.source.empty())
      throw ConfigError("kestrel scene " + a.kind + ": unexpected argument '" + a.source + "'");
    models::ProceduralOptions o = a.hard;
    o.kind = a.kind;
    o.seed = a.seed;
    o.density_per_m2 = a.density;
    o.length_m = a.length;
    o.width_m = a.width;
    o.radius_min_m = a.radius_min;
    o.radius_max_m = a.radius_max;
    o.branches = a.branches;
    o.clear_radius_m = a.clear_radius;
    scene = models::generate_scene(o);
  }
  models::save_scene(scene, a.out);
  print_summary(scene, a.out);
  return 0;
}

}  // namespace

Command add_scene_command(CLI::App& app) {
  auto args = std::make_shared<SceneArgs>();
  CLI::App* sub =
      app.add_subcommand("scene",
                         "Write a procedural scene (forest, blocks, rings, pillars, corridor; hard "
                         "worlds wall, canopy, dead_end, overhang), "
                         "import published assets "
                         "(import URDF_DIR|URDF|SDF), or check a scene file (check FILE)");
  sub->add_option("kind", args->kind,
                  "forest | blocks | rings | pillars | corridor | wall | canopy | dead_end | "
                  "overhang | import | check")
      ->required();
  sub->add_option("source", args->source,
                  "import: URDF file or folder, or SDF world; check: the scene file");
  sub->add_option("-o,--out", args->out, "Scene file to write");
  sub->add_option("--seed", args->seed, "Random seed (same seed, same file)");
  auto optional = [sub](const char* flag, std::optional<double>& target, const char* help) {
    sub->add_option_function<double>(
        flag, [&target](const double& v) { target = v; }, help);
  };
  optional("--density", args->density,
           "Obstacles per m^2 (forest default 0.04 = 1/25, the paper's)");
  optional("--length", args->length, "Start -> goal distance in m (forest default 50)");
  optional("--width", args->width, "Course width in m (forest default 20)");
  optional("--radius-min", args->radius_min, "Smallest obstacle radius in m (forest default 0.15)");
  optional("--radius-max", args->radius_max, "Largest obstacle radius in m (forest default 0.35)");
  sub->add_option("--clear-radius", args->clear_radius,
                  "Obstacle-free radius around start and goal in m (2)");
  sub->add_flag("--branches", args->branches, "forest: add branches (capsules) to the trunks");
  models::ProceduralOptions& h = args->hard;
  sub->add_option("--walls", h.walls, "wall: number of walls (1)");
  sub->add_option("--window-size", h.window_size_m, "wall: window edge / gap width in m (1.6)");
  sub->add_option("--window-height", h.window_height_m, "wall: window centre height in m (1.5)");
  sub->add_option("--window-offset", h.window_offset_m,
                  "wall: window centre off the start-goal line in m, side from the seed (0.6)");
  sub->add_flag("--gap", h.gap, "wall: a full-height gap instead of a window");
  sub->add_option("--branch-count", h.branches_per_tree,
                  "canopy: mean branches per tree (Poisson, 6)");
  return [args] { return run_scene(*args); };
}

}  // namespace kestrel::cli
