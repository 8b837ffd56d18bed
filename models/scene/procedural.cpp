#include "models/scene/procedural.hpp"

#include <cmath>
#include <cstdio>

#include "executive/base/error.hpp"
#include "executive/base/random.hpp"

namespace kestrel::models {
namespace {

// Coordinates are rounded to 0.1 mm: short, readable numbers in the file, and the file
// reads back to exactly the generated scene.
double round4(double v) { return std::round(v * 1e4) / 1e4; }
Eigen::Vector3d round4(const Eigen::Vector3d& v) {
  return {round4(v.x()), round4(v.y()), round4(v.z())};
}

constexpr double kTreeHeight_m = 10.0;   // well above the 1.5 m flight height
constexpr double kCourseMargin_m = 5.0;  // obstacles also fill 5 m before start / after goal

std::string fmt(const char* f, double a, double b = 0, double c = 0, double d = 0, double e = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c, d, e);
  return buf;
}

// The options with every default filled in.
struct Opts {
  std::string kind;
  std::uint64_t seed;
  double density_per_m2, length_m, width_m, radius_min_m, radius_max_m;
  bool branches;
  double clear_radius_m, flight_height_m;
  int walls;
  double window_size_m, window_height_m, window_offset_m;
  bool gap;
  double branches_per_tree;
};

Opts resolve(const ProceduralOptions& o) {
  return {o.kind,
          o.seed,
          *o.density_per_m2,
          *o.length_m,
          *o.width_m,
          *o.radius_min_m,
          *o.radius_max_m,
          o.branches,
          o.clear_radius_m,
          o.flight_height_m,
          o.walls,
          o.window_size_m,
          o.window_height_m,
          o.window_offset_m,
          o.gap,
          o.branches_per_tree};
}

struct Course {
  Eigen::Vector3d start, goal;
  double clear_m;
  // True when `shape` keeps the clear zone around start and goal.
  bool clear_of(const Shape& shape) const {
    return distance_to_shape(shape, start) >= clear_m && distance_to_shape(shape, goal) >= clear_m;
  }
};

Course straight_course(const Opts& o) {
  return {Eigen::Vector3d(0, 0, o.flight_height_m),
          Eigen::Vector3d(o.length_m, 0, o.flight_height_m), o.clear_radius_m};
}

Scene base_scene(const Opts& o, const Course& c, double top_m) {
  Scene s;
  s.name = o.kind + "_seed_" + std::to_string(o.seed);
  s.start = c.start;
  s.goal = c.goal;
  s.start_yaw_rad = 0;
  s.ground_plane = true;
  s.ground_z_m = 0;
  const double half_w = 0.5 * o.width_m;
  s.bounds = Eigen::AlignedBox3d(
      Eigen::Vector3d(-2 * kCourseMargin_m, -half_w - 2 * kCourseMargin_m, 0),
      Eigen::Vector3d(o.length_m + 2 * kCourseMargin_m, half_w + 2 * kCourseMargin_m, top_m));
  return s;
}

// Poisson point process on the rectangle x in [x0, x1], y in [y0, y1]: count ~
// Poisson(density * area), positions uniform. Calls place(x, y) for each point.
template <typename Place>
void poisson_points(Random& rng, double density, double x0, double x1, double y0, double y1,
                    Place&& place) {
  const std::int64_t n = rng.poisson(density * (x1 - x0) * (y1 - y0));
  for (std::int64_t i = 0; i < n; ++i) {
    const double x = rng.uniform(x0, x1);
    const double y = rng.uniform(y0, y1);
    place(x, y);
  }
}

void add(Scene& s, Shape shape, std::string name) {
  Obstacle o;
  o.shape = std::move(shape);
  o.name = std::move(name);
  s.obstacles.push_back(std::move(o));
}

// --- forest ----------------------------------------------------------------------------
// Vertical trunks from the ground to kTreeHeight_m, radius uniform in the range. Optional
// branches: Poisson(3) capsules per tree, 0.8..2.0 m long, from 1 m above ground to the
// top, tilted 0..30 degrees upward, radius 0.3 x trunk (at least 3 cm).
Scene make_forest(const Opts& o) {
  Random rng(Random::derive(o.seed, "forest"));
  const Course course = straight_course(o);
  Scene s = base_scene(o, course, kTreeHeight_m + 2);
  int tree = 0;
  poisson_points(rng, o.density_per_m2, -kCourseMargin_m, o.length_m + kCourseMargin_m,
                 -0.5 * o.width_m, 0.5 * o.width_m, [&](double x, double y) {
                   // Draw every number of the tree first, so a rejected tree consumes the
                   // same randomness as a kept one (neighbours do not shift).
                   const double r = rng.uniform(o.radius_min_m, o.radius_max_m);
                   Cylinder trunk;
                   trunk.center = round4(Eigen::Vector3d(x, y, 0.5 * kTreeHeight_m));
                   trunk.radius_m = round4(r);
                   trunk.height_m = kTreeHeight_m;
                   const std::int64_t n_branches = rng.poisson(3.0);
                   std::vector<Capsule> branches;
                   for (std::int64_t b = 0; b < n_branches; ++b) {
                     const double z = rng.uniform(1.0, kTreeHeight_m - 0.5);
                     const double azimuth = rng.uniform(0, 2 * M_PI);
                     const double tilt = rng.uniform(0, M_PI / 6);
                     const double len = rng.uniform(0.8, 2.0);
                     Capsule c;
                     c.a = round4(Eigen::Vector3d(x, y, z));
                     c.b = round4(c.a + len * Eigen::Vector3d(std::cos(azimuth) * std::cos(tilt),
                                                              std::sin(azimuth) * std::cos(tilt),
                                                              std::sin(tilt)));
                     c.radius_m = round4(std::max(0.03, 0.3 * r));
                     branches.push_back(c);
                   }
                   if (!course.clear_of(trunk)) return;
                   const std::string name = "tree_" + std::to_string(tree++);
                   add(s, trunk, name);
                   if (!o.branches) return;
                   int k = 0;
                   for (const auto& c : branches)
                     if (course.clear_of(c)) add(s, c, name + "/branch_" + std::to_string(k++));
                 });
  s.description =
      "forest: seed " + std::to_string(o.seed) +
      fmt(", %.6g trees/m^2 (Poisson), course %.6g m x %.6g m, trunk radius %.6g..%.6g m",
          o.density_per_m2, o.length_m, o.width_m, o.radius_min_m, o.radius_max_m) +
      (o.branches ? ", with branches" : "") + fmt(", clear zone %.6g m", o.clear_radius_m);
  return s;
}

// --- blocks ----------------------------------------------------------------------------
// The paper's AirSim scene 1: a dense field of cubes (edge 1..3 m, random yaw, on the
// ground or floating up to 3 m), horizontal beams across the course (0.3..0.6 m thick,
// 4..10 m long, 1..3.5 m above ground: they force vertical avoidance) and spheres
// (radius in the radius range, centre 0.5..4 m high). Shares: 50 % / 20 % / 30 %.
Scene make_blocks(const Opts& o) {
  Random rng(Random::derive(o.seed, "blocks"));
  const Course course = straight_course(o);
  Scene s = base_scene(o, course, 8);
  int index = 0;
  poisson_points(
      rng, o.density_per_m2, -kCourseMargin_m, o.length_m + kCourseMargin_m, -0.5 * o.width_m,
      0.5 * o.width_m, [&](double x, double y) {
        const double pick = rng.uniform();
        const double u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform(), u4 = rng.uniform();
        Shape shape;
        std::string kind;
        if (pick < 0.5) {
          Box b;
          const double edge = 1.0 + 2.0 * u1;
          const double lift = u2 < 0.5 ? 0.0 : 3.0 * u3;
          b.center = round4(Eigen::Vector3d(x, y, 0.5 * edge + lift));
          b.size_m = Eigen::Vector3d::Constant(round4(edge));
          b.orientation = Eigen::AngleAxisd(round4(u4 * M_PI / 2), Eigen::Vector3d::UnitZ());
          shape = b;
          kind = "cube";
        } else if (pick < 0.7) {
          Box b;
          const double thick = 0.3 + 0.3 * u1;
          const double len = 4.0 + 6.0 * u2;
          b.center = round4(Eigen::Vector3d(x, y, 1.0 + 2.5 * u3));
          b.size_m = round4(Eigen::Vector3d(thick, len, thick));
          b.orientation =
              Eigen::AngleAxisd(round4((u4 - 0.5) * M_PI / 3), Eigen::Vector3d::UnitZ());
          shape = b;
          kind = "beam";
        } else {
          Sphere sp;
          sp.center = round4(Eigen::Vector3d(x, y, 0.5 + 3.5 * u1));
          sp.radius_m = round4(o.radius_min_m + (o.radius_max_m - o.radius_min_m) * u2);
          shape = sp;
          kind = "sphere";
        }
        if (course.clear_of(shape)) add(s, shape, kind + "_" + std::to_string(index++));
      });
  s.description = "blocks: seed " + std::to_string(o.seed) +
                  fmt(", %.6g obstacles/m^2 (Poisson; cubes 50 %%, beams 20 %%, spheres 30 %%), "
                      "course %.6g m x %.6g m, "
                      "sphere radius %.6g..%.6g m",
                      o.density_per_m2, o.length_m, o.width_m, o.radius_min_m, o.radius_max_m);
  return s;
}

// --- rings -----------------------------------------------------------------------------
// The paper's AirSim scene 2: rings standing across the course (normal along x) every
// 6..10 m, ring radius in the radius range, centre within +-1 m of the course line
// (laterally and vertically), tube radius 0.1 m, each built from 16 capsules. Between
// rings, a few posts (Poisson, density = the density option) so the way around a ring is
// not free either.
Scene make_rings(const Opts& o) {
  Random rng(Random::derive(o.seed, "rings"));
  const Course course = straight_course(o);
  Scene s = base_scene(o, course, 8);
  constexpr int kSegments = 16;
  constexpr double kTube_m = 0.1;
  int ring = 0;
  for (double x = course.clear_m + 4.0 + rng.uniform(0, 2); x < o.length_m - course.clear_m - 2.0;
       x += rng.uniform(6.0, 10.0)) {
    const double radius = rng.uniform(o.radius_min_m, o.radius_max_m);
    const double cy = rng.uniform(-1, 1);
    const double cz = std::max(o.flight_height_m + rng.uniform(-1, 1), radius + kTube_m + 0.2);
    const std::string name = "ring_" + std::to_string(ring++);
    for (int k = 0; k < kSegments; ++k) {
      const double a0 = 2 * M_PI * k / kSegments, a1 = 2 * M_PI * (k + 1) / kSegments;
      Capsule c;
      c.a = round4(Eigen::Vector3d(x, cy + radius * std::cos(a0), cz + radius * std::sin(a0)));
      c.b = round4(Eigen::Vector3d(x, cy + radius * std::cos(a1), cz + radius * std::sin(a1)));
      c.radius_m = kTube_m;
      add(s, c, name + "/segment_" + std::to_string(k));
    }
  }
  int post = 0;
  poisson_points(rng, o.density_per_m2, -kCourseMargin_m, o.length_m + kCourseMargin_m,
                 -0.5 * o.width_m, 0.5 * o.width_m, [&](double x, double y) {
                   Cylinder c;
                   c.center = round4(Eigen::Vector3d(x, y, 3.0));
                   c.radius_m = 0.2;
                   c.height_m = 6.0;
                   // Posts stay off the ring axes (2.5 m) so the rings remain passable.
                   if (std::abs(y) < 2.5 || !course.clear_of(c)) return;
                   add(s, c, "post_" + std::to_string(post++));
                 });
  s.description =
      "rings: seed " + std::to_string(o.seed) +
      fmt(", a ring every 6..10 m (radius %.6g..%.6g m, tube 0.1 m), posts %.6g /m^2 off the axis, "
          "course %.6g m x %.6g m",
          o.radius_min_m, o.radius_max_m, o.density_per_m2, o.length_m, o.width_m);
  return s;
}

// --- pillars ---------------------------------------------------------------------------
// The paper's AirSim scene 3 ("wilderness with large cylinders"): vertical cylinders of
// radius in the (large) radius range, 15 m tall, Poisson at the density.
Scene make_pillars(const Opts& o) {
  Random rng(Random::derive(o.seed, "pillars"));
  const Course course = straight_course(o);
  Scene s = base_scene(o, course, 17);
  int index = 0;
  poisson_points(rng, o.density_per_m2, -kCourseMargin_m, o.length_m + kCourseMargin_m,
                 -0.5 * o.width_m, 0.5 * o.width_m, [&](double x, double y) {
                   Cylinder c;
                   c.center = round4(Eigen::Vector3d(x, y, 7.5));
                   c.radius_m = round4(rng.uniform(o.radius_min_m, o.radius_max_m));
                   c.height_m = 15.0;
                   if (course.clear_of(c)) add(s, c, "pillar_" + std::to_string(index++));
                 });
  s.description = "pillars: seed " + std::to_string(o.seed) +
                  fmt(", %.6g pillars/m^2 (Poisson), radius %.6g..%.6g m, course %.6g m x %.6g m",
                      o.density_per_m2, o.radius_min_m, o.radius_max_m, o.length_m, o.width_m);
  return s;
}

// --- corridor --------------------------------------------------------------------------
// The paper's AirSim scene 4: a circular corridor of centre-line radius 30 m turning
// left (centre (0, 30)), walls of 0.3 m thick, 5 m tall boxes on both sides, obstacles
// (vertical cylinders, radius range, Poisson at the density) inside. The start is at
// arc length 0 heading +x; the goal at arc length `length_m`. A goal that moves along
// the arc (the paper's reference waypoints) is the flight's business (plugins/goal): the
// scene states the arc (`goal_arc`, centre and turn; the radius is the start's distance).
Scene make_corridor(const Opts& o) {
  Random rng(Random::derive(o.seed, "corridor"));
  constexpr double kArcRadius_m = 30.0;
  const Eigen::Vector2d centre(0, kArcRadius_m);
  auto on_arc = [&](double s_m, double offset_m) {  // offset > 0 = outward (to the right)
    const double th = s_m / kArcRadius_m;
    const double r = kArcRadius_m + offset_m;
    return Eigen::Vector2d(centre.x() + r * std::sin(th), centre.y() - r * std::cos(th));
  };
  const double end_s = o.length_m + kCourseMargin_m;
  const Eigen::Vector2d g = on_arc(o.length_m, 0);
  Course course{Eigen::Vector3d(0, 0, o.flight_height_m),
                Eigen::Vector3d(g.x(), g.y(), o.flight_height_m), o.clear_radius_m};
  Scene s;
  s.name = "corridor_seed_" + std::to_string(o.seed);
  s.start = course.start;
  s.goal = round4(course.goal);
  course.goal = s.goal;
  const double outer = kArcRadius_m + 0.5 * o.width_m + 10;
  s.bounds = Eigen::AlignedBox3d(Eigen::Vector3d(-outer, centre.y() - outer, 0),
                                 Eigen::Vector3d(outer, centre.y() + outer, 7));
  // Walls: segments of ~2 m along each side, from arc length -margin to end.
  const double wall_t = 0.3;
  int wall = 0;
  for (int side = -1; side <= 1; side += 2) {
    const double offset = side * (0.5 * o.width_m + 0.5 * wall_t);
    const double r = kArcRadius_m + offset;
    const int n = static_cast<int>(std::ceil((end_s + kCourseMargin_m) * r / kArcRadius_m / 2.0));
    const double ds = (end_s + kCourseMargin_m) / n;  // centre-line arc length per segment
    for (int k = 0; k < n; ++k) {
      const double s0 = -kCourseMargin_m + k * ds, s1 = s0 + ds;
      const Eigen::Vector2d p0 = on_arc(s0, offset), p1 = on_arc(s1, offset);
      Box b;
      const Eigen::Vector2d mid = 0.5 * (p0 + p1);
      b.center = round4(Eigen::Vector3d(mid.x(), mid.y(), 2.5));
      // Slightly longer than the chord so neighbouring segments overlap (no slits).
      b.size_m = round4(Eigen::Vector3d((p1 - p0).norm() + 0.1, wall_t, 5.0));
      b.orientation = Eigen::AngleAxisd(round4(std::atan2(p1.y() - p0.y(), p1.x() - p0.x())),
                                        Eigen::Vector3d::UnitZ());
      add(s, b, std::string(side < 0 ? "inner" : "outer") + "_wall_" + std::to_string(wall++));
    }
  }
  // Obstacles: Poisson in (arc length, offset) coordinates; the area element of the
  // annulus is r ds' = (R + offset) ds, so the count uses the true annulus area.
  const double half_w = 0.5 * o.width_m;
  const double area = (end_s + kCourseMargin_m) * o.width_m;  // exact for an annulus sector
  const std::int64_t n = rng.poisson(o.density_per_m2 * area);
  int index = 0;
  for (std::int64_t i = 0; i < n; ++i) {
    // Area-uniform in the sector: offset with density ~ (R + offset).
    const double u = rng.uniform();
    const double r_in = kArcRadius_m - half_w, r_out = kArcRadius_m + half_w;
    const double r = std::sqrt(r_in * r_in + u * (r_out * r_out - r_in * r_in));
    const double s_m = rng.uniform(-kCourseMargin_m, end_s);
    const double radius = rng.uniform(o.radius_min_m, o.radius_max_m);
    const Eigen::Vector2d p = on_arc(s_m, r - kArcRadius_m);
    Cylinder c;
    c.center = round4(Eigen::Vector3d(p.x(), p.y(), 2.5));
    c.radius_m = round4(radius);
    c.height_m = 5.0;
    // Keep 0.5 m from the walls so no obstacle seals the corridor against a wall.
    if (std::abs(r - kArcRadius_m) > half_w - radius - 0.5) continue;
    if (course.clear_of(c)) add(s, c, "obstacle_" + std::to_string(index++));
  }
  s.goal_arc = GoalArc{centre, true};
  s.description =
      "corridor: seed " + std::to_string(o.seed) +
      fmt(", circular corridor, centre (0, %.6g) m, centre-line radius %.6g m, width %.6g m, "
          "goal at arc length %.6g m; obstacles %.6g /m^2",
          kArcRadius_m, kArcRadius_m, o.width_m, o.length_m, o.density_per_m2) +
      fmt(", radius %.6g..%.6g m", o.radius_min_m, o.radius_max_m);
  return s;
}

// --- hard worlds -----------------------------------------------------------------------
// Traps for a mapless planner (docs/results.md "Hard worlds"). Their ceiling is the scene
// bounds' top (kHardTop_m): a wall reaches it, so the only way through is its window.
constexpr double kHardTop_m = 6.0;
constexpr double kWallThickness_m = 0.3;

// An axis-aligned box from its corner coordinates (world frame).
Box aligned_box(double x0, double x1, double y0, double y1, double z0, double z1) {
  Box b;
  b.center = round4(Eigen::Vector3d(0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (z0 + z1)));
  b.size_m = round4(Eigen::Vector3d(x1 - x0, y1 - y0, z1 - z0));
  return b;
}

// Thin posts (vertical cylinders, radius range, course height) at the density, kept
// `keep_out` away from the given shapes, so a window or gap is never sealed by a post.
void add_posts(Scene& s, Random& rng, const Opts& o, const Course& course,
               const std::vector<Shape>& keep_off, double keep_out_m) {
  int post = 0;
  poisson_points(
      rng, o.density_per_m2, -kCourseMargin_m, o.length_m + kCourseMargin_m, -0.5 * o.width_m,
      0.5 * o.width_m, [&](double x, double y) {
        Cylinder c;
        c.center = round4(Eigen::Vector3d(x, y, 0.5 * kHardTop_m));
        c.radius_m = round4(rng.uniform(o.radius_min_m, o.radius_max_m));
        c.height_m = kHardTop_m;
        if (!course.clear_of(c)) return;
        for (const auto& k : keep_off)
          if (distance_to_shape(k, Eigen::Vector3d(x, y, c.center.z())) < c.radius_m + keep_out_m)
            return;
        add(s, c, "post_" + std::to_string(post++));
      });
}

// wall: `walls` walls across the whole scene width (x evenly spaced), 0.3 m thick, as
// tall as the ceiling, each with a window (or a full-height gap) whose side of the line
// is drawn from the seed; posts between the walls, 1.5 m off them.
Scene make_wall(const Opts& o) {
  Random rng(Random::derive(o.seed, "wall"));
  const Course course = straight_course(o);
  Scene s = base_scene(o, course, kHardTop_m);
  const double y0 = s.bounds.min().y(), y1 = s.bounds.max().y();
  const double half = 0.5 * o.window_size_m;
  std::vector<Shape> walls;
  for (int i = 0; i < o.walls; ++i) {
    const double x = o.length_m * (i + 1) / (o.walls + 1);
    const double side = rng.uniform() < 0.5 ? -1.0 : 1.0;
    const double wy = side * o.window_offset_m;
    const double x0 = x - 0.5 * kWallThickness_m, x1 = x + 0.5 * kWallThickness_m;
    const std::string name = "wall_" + std::to_string(i);
    std::vector<std::pair<Box, std::string>> parts = {
        {aligned_box(x0, x1, y0, wy - half, 0, kHardTop_m), "/right"},
        {aligned_box(x0, x1, wy + half, y1, 0, kHardTop_m), "/left"}};
    if (!o.gap) {
      const double z0 = o.window_height_m - half, z1 = o.window_height_m + half;
      if (z0 > 0) parts.push_back({aligned_box(x0, x1, wy - half, wy + half, 0, z0), "/below"});
      parts.push_back({aligned_box(x0, x1, wy - half, wy + half, z1, kHardTop_m), "/above"});
    }
    for (auto& [box, part] : parts) {
      walls.push_back(box);
      add(s, box, name + part);
    }
  }
  add_posts(s, rng, o, course, walls, 1.5);
  s.description =
      "wall: seed " + std::to_string(o.seed) + ", " + std::to_string(o.walls) +
      fmt(" wall(s) 0.3 m thick, %.6g m tall, across the scene, each with", kHardTop_m) +
      (o.gap ? fmt(" a full-height gap %.6g m wide", o.window_size_m)
             : fmt(" a window %.6g m x %.6g m centred %.6g m high", o.window_size_m,
                   o.window_size_m, o.window_height_m)) +
      fmt(", %.6g m off the line (side from the seed); posts %.6g /m^2, course %.6g m x %.6g m",
          o.window_offset_m, o.density_per_m2, o.length_m, o.width_m);
  return s;
}

// canopy: trees as in the forest, with branches as cylinders (Poisson(branches_per_tree)
// per tree, 1.0..2.5 m long, 0.5..4 m above ground, tilted 0..20 degrees upward, radius
// 0.25 x trunk, at least 4 cm): the space between branches, and above them, is the way.
Scene make_canopy(const Opts& o) {
  Random rng(Random::derive(o.seed, "canopy"));
  const Course course = straight_course(o);
  Scene s = base_scene(o, course, kTreeHeight_m + 2);
  int tree = 0;
  poisson_points(rng, o.density_per_m2, -kCourseMargin_m, o.length_m + kCourseMargin_m,
                 -0.5 * o.width_m, 0.5 * o.width_m, [&](double x, double y) {
                   const double r = rng.uniform(o.radius_min_m, o.radius_max_m);
                   Cylinder trunk;
                   trunk.center = round4(Eigen::Vector3d(x, y, 0.5 * kTreeHeight_m));
                   trunk.radius_m = round4(r);
                   trunk.height_m = kTreeHeight_m;
                   const std::int64_t n = rng.poisson(o.branches_per_tree);
                   std::vector<Cylinder> branches;
                   for (std::int64_t b = 0; b < n; ++b) {
                     const double z = rng.uniform(0.5, 4.0);
                     const double azimuth = rng.uniform(0, 2 * M_PI);
                     const double tilt = rng.uniform(0, M_PI / 9);
                     const double len = rng.uniform(1.0, 2.5);
                     const Eigen::Vector3d d(std::cos(azimuth) * std::cos(tilt),
                                             std::sin(azimuth) * std::cos(tilt), std::sin(tilt));
                     Cylinder c;
                     c.center = round4(Eigen::Vector3d(x, y, z) + 0.5 * len * d);
                     c.axis = round4(d).normalized();
                     c.radius_m = round4(std::max(0.04, 0.25 * r));
                     c.height_m = round4(len);
                     branches.push_back(c);
                   }
                   if (!course.clear_of(trunk)) return;
                   const std::string name = "tree_" + std::to_string(tree++);
                   add(s, trunk, name);
                   int k = 0;
                   for (const auto& c : branches)
                     if (course.clear_of(c)) add(s, c, name + "/branch_" + std::to_string(k++));
                 });
  s.description =
      "canopy: seed " + std::to_string(o.seed) +
      fmt(", %.6g trees/m^2 (Poisson), %.6g branches per tree (Poisson, cylinders 1..2.5 m, "
          "0.5..4 m high), course %.6g m x %.6g m, trunk radius %.6g",
          o.density_per_m2, o.branches_per_tree, o.length_m, o.width_m, o.radius_min_m) +
      fmt("..%.6g m", o.radius_max_m);
  return s;
}

// dead_end: a U-shaped pocket (walls 0.3 m thick, ceiling-tall) across the line halfway,
// open toward the start: inner width 4..8 m, depth 6..10 m, centre within +-1 m of the
// line (from the seed). The way is around it; posts elsewhere, 1.5 m off the walls.
Scene make_dead_end(const Opts& o) {
  Random rng(Random::derive(o.seed, "dead_end"));
  const Course course = straight_course(o);
  Scene s = base_scene(o, course, kHardTop_m);
  const double inner = rng.uniform(4.0, 8.0);
  const double depth = rng.uniform(6.0, 10.0);
  const double cy = rng.uniform(-1.0, 1.0);
  const double back = 0.5 * o.length_m, t = kWallThickness_m;
  const double ya = cy - 0.5 * inner, yb = cy + 0.5 * inner;
  std::vector<Shape> walls = {aligned_box(back, back + t, ya - t, yb + t, 0, kHardTop_m),
                              aligned_box(back - depth, back, ya - t, ya, 0, kHardTop_m),
                              aligned_box(back - depth, back, yb, yb + t, 0, kHardTop_m)};
  const char* names[] = {"pocket/back", "pocket/right", "pocket/left"};
  for (int i = 0; i < 3; ++i) add(s, walls[i], names[i]);
  add_posts(s, rng, o, course, walls, 1.5);
  s.description =
      "dead_end: seed " + std::to_string(o.seed) +
      fmt(", U pocket open toward the start, back wall at x = %.6g m, inner width %.4g m, depth "
          "%.4g m, centre y %.4g m, walls %.6g m tall",
          back, inner, depth, cy, kHardTop_m) +
      fmt("; posts %.6g /m^2, course %.6g m x %.6g m", o.density_per_m2, o.length_m, o.width_m);
  return s;
}

// overhang: beams across the whole scene width every 8..14 m (0.4 m square section,
// bottom 0.9..1.7 m above ground, so they cross the flight height: under or over), and
// floating boxes at head height (edge 0.8..2 m, centre 1..2.5 m high, Poisson at the
// density, 1.5 m off the beams).
Scene make_overhang(const Opts& o) {
  Random rng(Random::derive(o.seed, "overhang"));
  const Course course = straight_course(o);
  Scene s = base_scene(o, course, kHardTop_m);
  const double y0 = s.bounds.min().y(), y1 = s.bounds.max().y();
  std::vector<Shape> beams;
  int beam = 0;
  for (double x = course.clear_m + 4.0 + rng.uniform(0, 2); x < o.length_m - course.clear_m - 2.0;
       x += rng.uniform(8.0, 14.0)) {
    const double bottom = rng.uniform(0.9, 1.7);
    const Box b = aligned_box(x - 0.2, x + 0.2, y0, y1, bottom, bottom + 0.4);
    beams.push_back(b);
    add(s, b, "beam_" + std::to_string(beam++));
  }
  int box = 0;
  poisson_points(rng, o.density_per_m2, -kCourseMargin_m, o.length_m + kCourseMargin_m,
                 -0.5 * o.width_m, 0.5 * o.width_m, [&](double x, double y) {
                   const double edge = rng.uniform(0.8, 2.0);
                   const double z = rng.uniform(1.0, 2.5);
                   const double yaw = rng.uniform(0, M_PI / 2);
                   Box b;
                   b.center = round4(Eigen::Vector3d(x, y, z));
                   b.size_m = Eigen::Vector3d::Constant(round4(edge));
                   b.orientation = Eigen::AngleAxisd(round4(yaw), Eigen::Vector3d::UnitZ());
                   if (!course.clear_of(b)) return;
                   for (const auto& k : beams)
                     if (std::abs(std::get<Box>(k).center.x() - x) < 0.5 * edge * M_SQRT2 + 1.7)
                       return;
                   add(s, b, "box_" + std::to_string(box++));
                 });
  s.description =
      "overhang: seed " + std::to_string(o.seed) +
      fmt(", beams across the scene every 8..14 m (0.4 m section, bottom 0.9..1.7 m high), "
          "head-height boxes %.6g /m^2, course %.6g m x %.6g m",
          o.density_per_m2, o.length_m, o.width_m);
  return s;
}

}  // namespace

const std::vector<std::string>& procedural_kinds() {
  static const std::vector<std::string> kinds{"forest", "blocks", "rings",    "pillars", "corridor",
                                              "wall",   "canopy", "dead_end", "overhang"};
  return kinds;
}

ProceduralOptions kind_defaults(const ProceduralOptions& in) {
  ProceduralOptions o = in;
  struct Defaults {
    double density, length, width, rmin, rmax;
  };
  Defaults d{};
  if (o.kind == "forest") {
    // Paper: 1/25 trees per m^2; course 50 m (the evaluation needs >= 40 m), 20 m wide.
    d = {1.0 / 25, 50, 20, 0.15, 0.35};
  } else if (o.kind == "blocks") {
    d = {1.0 / 30, 50, 20, 0.5, 1.2};
  } else if (o.kind == "rings") {
    d = {1.0 / 50, 50, 20, 1.0, 1.4};
  } else if (o.kind == "pillars") {
    d = {1.0 / 120, 100, 40, 1.0, 3.0};
  } else if (o.kind == "corridor") {
    d = {1.0 / 20, 60, 8, 0.2, 0.5};
  } else if (o.kind == "wall" || o.kind == "dead_end") {
    d = {1.0 / 100, 50, 20, 0.15, 0.3};  // density: posts
  } else if (o.kind == "canopy") {
    d = {1.0 / 25, 50, 20, 0.15, 0.35};  // the canopy: the forest density
  } else if (o.kind == "overhang") {
    d = {1.0 / 40, 50, 20, 0.5, 1.0};  // density: head-height boxes
  } else {
    std::string list;
    for (const auto& k : procedural_kinds()) list += (list.empty() ? "" : ", ") + k;
    throw ConfigError("scene kind '" + o.kind + "' is unknown (known: " + list + ")");
  }
  if (!o.density_per_m2) o.density_per_m2 = d.density;
  if (!o.length_m) o.length_m = d.length;
  if (!o.width_m) o.width_m = d.width;
  if (!o.radius_min_m) o.radius_min_m = d.rmin;
  if (!o.radius_max_m) o.radius_max_m = std::max(d.rmax, *o.radius_min_m);
  return o;
}

double placement_area_m2(const ProceduralOptions& options) {
  const Opts o = resolve(kind_defaults(options));
  if (o.kind == "corridor") return (o.length_m + 2 * kCourseMargin_m) * o.width_m;
  return (o.length_m + 2 * kCourseMargin_m) * o.width_m;
}

Scene generate_scene(const ProceduralOptions& options) {
  const Opts o = resolve(kind_defaults(options));
  auto check = [&o](bool ok, const std::string& what) {
    if (!ok) throw ConfigError("scene " + o.kind + ": " + what);
  };
  check(std::isfinite(o.density_per_m2) && o.density_per_m2 >= 0 && o.density_per_m2 <= 10,
        fmt("--density must be in [0, 10] per m^2 (got %g)", o.density_per_m2));
  check(std::isfinite(o.length_m) && o.length_m > 0 && o.length_m <= 10000,
        fmt("--length must be in (0, 10000] m (got %g)", o.length_m));
  check(std::isfinite(o.width_m) && o.width_m > 0 && o.width_m <= 10000,
        fmt("--width must be in (0, 10000] m (got %g)", o.width_m));
  check(o.density_per_m2 * (o.length_m + 2 * kCourseMargin_m) * o.width_m <= 1e6,
        fmt("--density x area must expect <= 1e6 obstacles (got %g)",
            o.density_per_m2 * (o.length_m + 2 * kCourseMargin_m) * o.width_m));
  check(o.radius_min_m > 0, fmt("--radius-min must be > 0 (got %g)", o.radius_min_m));
  check(o.radius_max_m <= 1000, fmt("--radius-max must be <= 1000 m (got %g)", o.radius_max_m));
  check(std::isfinite(o.clear_radius_m) && o.clear_radius_m <= 1000,
        fmt("clear radius must be <= 1000 m (got %g)", o.clear_radius_m));
  check(o.radius_max_m >= o.radius_min_m,
        fmt("--radius-max must be >= --radius-min (got %g < %g)", o.radius_max_m, o.radius_min_m));
  check(o.clear_radius_m >= 0, fmt("clear radius must be >= 0 (got %g)", o.clear_radius_m));
  if (o.kind == "corridor") {
    check(o.width_m < 40, fmt("corridor --width must be < 40 m (got %g)", o.width_m));
    check(o.length_m < 2 * M_PI * 30 - 15,
          fmt("corridor --length must be < 173 m, one turn (got %g)", o.length_m));
  }
  if (o.kind == "wall") {
    check(o.walls >= 1 && o.walls <= 10, fmt("--walls must be in 1..10 (got %g)", o.walls));
    check(o.window_size_m > 0.2 && o.window_size_m < o.width_m,
          fmt("--window-size must be in (0.2, width) m (got %g)", o.window_size_m));
    check(std::abs(o.window_offset_m) + 0.5 * o.window_size_m < 0.5 * o.width_m,
          fmt("--window-offset must keep the window inside the course (got %g m)",
              o.window_offset_m));
    check(o.gap || (o.window_height_m - 0.5 * o.window_size_m >= 0 &&
                    o.window_height_m + 0.5 * o.window_size_m < kHardTop_m),
          fmt("--window-height must keep the window between ground and 6 m (got %g m)",
              o.window_height_m));
  }
  if (o.kind == "canopy")
    check(
        std::isfinite(o.branches_per_tree) && o.branches_per_tree >= 0 && o.branches_per_tree <= 50,
        fmt("--branch-count must be in [0, 50] (got %g)", o.branches_per_tree));
  if (o.kind == "wall") return make_wall(o);
  if (o.kind == "canopy") return make_canopy(o);
  if (o.kind == "dead_end") return make_dead_end(o);
  if (o.kind == "overhang") return make_overhang(o);
  if (o.kind == "forest") return make_forest(o);
  if (o.kind == "blocks") return make_blocks(o);
  if (o.kind == "rings") return make_rings(o);
  if (o.kind == "pillars") return make_pillars(o);
  return make_corridor(o);
}

}  // namespace kestrel::models
