#include "models/collision/collision_world.hpp"

#include <fcl/fcl.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>
#include <variant>

#include "executive/base/error.hpp"
#include "executive/base/input_limits.hpp"

namespace kestrel::models {

// Segments shorter than this are probed as a sphere (a capsule of length 0 confuses GJK).
constexpr double kDegenerateSegment_m = 1e-9;

struct CollisionWorld::Fcl {
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> objects;  // one per obstacle body
  fcl::DynamicAABBTreeCollisionManagerd manager;
  std::shared_ptr<fcl::Capsuled> probe_capsule = std::make_shared<fcl::Capsuled>(0.1, 1.0);
  std::shared_ptr<fcl::Sphered> probe_sphere = std::make_shared<fcl::Sphered>(0.1);
  fcl::CollisionObjectd capsule_object{probe_capsule};
  fcl::CollisionObjectd sphere_object{probe_sphere};
  fcl::CollisionObjectd* probe = &sphere_object;
  // GJK distance with nearest points, NOT FCL's signed distance: its EPA (libccd, FCL
  // 0.7) aborts on an assertion or loops for some capsule/cylinder overlaps (FCL issues
  // #322, #578). On overlap FCL reports -1 and the depth is found below. The GJK tolerance
  // is tightened from FCL's 1e-6 so analytic clearances are met to 1e-9 m. FCL's own GJK
  // (GST_INDEP), not libccd's: libccd's doSimplex2 asserts, and so aborts the program, on a
  // capsule that ends on a cylinder's axis at its cap (fuzz_trajectory, reproducer
  // tests/fuzz/regressions/trajectory/capsule_end_on_cylinder_axis.tum).
  fcl::DistanceRequestd request{true, false, 0.0, 0.0, 1e-10, fcl::GST_INDEP};
  std::vector<Shape> shapes;  // per obstacle body, for the exact depth of primitives
  // Closed (watertight) meshes keep their triangles for the inside test.
  struct Solid {
    std::vector<Eigen::Vector3d> vertices;
    std::vector<Eigen::Vector3i> triangles;
  };
  std::vector<Solid> solids;  // per body; empty for primitives and open meshes
};

namespace {

std::string where(int index, int line) {
  std::string s = "obstacle " + std::to_string(index);
  if (line > 0) s += " (line " + std::to_string(line) + ")";
  return s;
}

void require_positive(double value, const char* key, int index, int line) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    std::ostringstream message;
    message << where(index, line) << ": '" << key << "' must be > 0 (got " << value << ")";
    throw ConfigError(message.str());
  }
}

fcl::Transform3d pose(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& translation) {
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.linear() = rotation.toRotationMatrix();
  tf.translation() = translation;
  return tf;
}

// Rotation taking local z onto `axis`.
Eigen::Quaterniond z_onto(const Eigen::Vector3d& axis) {
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis);
}

// Every edge shared by exactly two triangles: the mesh bounds a solid.
bool is_closed(const std::vector<Eigen::Vector3i>& triangles) {
  std::vector<std::pair<int, int>> edges;
  edges.reserve(3 * triangles.size());
  for (const auto& t : triangles)
    for (int k = 0; k < 3; ++k)
      edges.emplace_back(std::min(t[k], t[(k + 1) % 3]), std::max(t[k], t[(k + 1) % 3]));
  std::sort(edges.begin(), edges.end());
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i != 2) return false;
    i = j;
  }
  return !edges.empty();
}

// Point inside a closed mesh: parity of a ray's crossings (Moller-Trumbore). The ray
// direction is fixed and skewed so it does not run along the axes of typical meshes.
bool inside_solid(const std::vector<Eigen::Vector3d>& v,
                  const std::vector<Eigen::Vector3i>& triangles, const Eigen::Vector3d& p) {
  const Eigen::Vector3d dir = Eigen::Vector3d(0.5773, 0.5779, 0.5769).normalized();
  int crossings = 0;
  for (const auto& t : triangles) {
    const Eigen::Vector3d e1 = v[t[1]] - v[t[0]];
    const Eigen::Vector3d e2 = v[t[2]] - v[t[0]];
    const Eigen::Vector3d h = dir.cross(e2);
    const double det = e1.dot(h);
    if (std::abs(det) < 1e-15) continue;
    const Eigen::Vector3d s = p - v[t[0]];
    const double u = s.dot(h) / det;
    if (u < 0.0 || u > 1.0) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double w = dir.dot(q) / det;
    if (w < 0.0 || u + w > 1.0) continue;
    if (e2.dot(q) / det > 0.0) ++crossings;
  }
  return crossings % 2 == 1;
}

// Signed distance from a point to a primitive (negative inside), closed forms.
double point_signed_distance(const Shape& shape, const Eigen::Vector3d& p) {
  return std::visit(
      [&](const auto& s) -> double {
        using T = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<T, Sphere>) {
          return (p - s.center).norm() - s.radius_m;
        } else if constexpr (std::is_same_v<T, Capsule>) {
          const Eigen::Vector3d ab = s.b - s.a;
          const double l2 = ab.squaredNorm();
          const double u = l2 > 0.0 ? std::clamp((p - s.a).dot(ab) / l2, 0.0, 1.0) : 0.0;
          return (p - (s.a + u * ab)).norm() - s.radius_m;
        } else if constexpr (std::is_same_v<T, Cylinder>) {
          const Eigen::Vector3d n = s.axis.normalized();
          const Eigen::Vector3d q = p - s.center;
          const double z = q.dot(n);
          const Eigen::Vector2d d((q - z * n).norm() - s.radius_m, std::abs(z) - 0.5 * s.height_m);
          return std::min(d.maxCoeff(), 0.0) + d.cwiseMax(0.0).norm();
        } else if constexpr (std::is_same_v<T, Box>) {
          const Eigen::Vector3d q = s.orientation.normalized().conjugate() * (p - s.center);
          const Eigen::Vector3d d = q.cwiseAbs() - 0.5 * s.size_m;
          return std::min(d.maxCoeff(), 0.0) + d.cwiseMax(0.0).norm();
        } else {
          return 0.0;  // meshes are not asked
        }
      },
      shape);
}

// Minimum over u in [0, 1] of f(a + u (b - a)) for f convex along the segment (the signed
// distance of a convex body is convex), by golden-section search.
template <typename F>
double minimise_on_segment(F&& f, double* u_out) {
  constexpr double kInvPhi = 0.6180339887498949;
  double lo = 0.0, hi = 1.0;
  double x1 = hi - kInvPhi * (hi - lo), x2 = lo + kInvPhi * (hi - lo);
  double f1 = f(x1), f2 = f(x2);
  for (int i = 0; i < 80 && hi - lo > 1e-13; ++i) {
    if (f1 <= f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - kInvPhi * (hi - lo);
      f1 = f(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + kInvPhi * (hi - lo);
      f2 = f(x2);
    }
  }
  // The ends too: the minimum may sit on one.
  double best_u = f1 <= f2 ? x1 : x2;
  double best = std::min(f1, f2);
  for (double u : {0.0, 1.0}) {
    const double v = f(u);
    if (v < best) {
      best = v;
      best_u = u;
    }
  }
  *u_out = best_u;
  return best;
}

std::intptr_t tag_of(const fcl::CollisionObjectd* object) {
  return reinterpret_cast<std::intptr_t>(object->getUserData());  // body + 1, 0 = probe
}

struct SceneQuery {
  CollisionWorld* world = nullptr;
  SweptDistance best;
};

}  // namespace

namespace {

// The last check before FCL (its tree build faults, libccd asserts on coordinates near
// 1e300), for scenes made in code (procedural, imported) as much as read from a file:
// every point and length finite and within 4 x kMaxCoordinateM (the readers' own limit
// is 1e6 m per number, so a valid file never reaches this).
void check_limits(const Scene& scene) {
  const double limit = 4 * kMaxCoordinateM;
  auto ok = [&](const Eigen::Vector3d& v) {
    return v.allFinite() && v.cwiseAbs().maxCoeff() <= limit;
  };
  // The sign of a length is checked below, with its own message.
  auto ok_length = [&](double v) { return within(v, limit); };
  const std::string name = scene.name.empty() ? std::string("scene") : "scene '" + scene.name + "'";
  if (!ok(scene.start) || !ok(scene.goal) || !within(scene.ground_z_m, limit))
    throw ConfigError(name + ": start, goal or ground beyond +-4e6 m");
  for (std::size_t i = 0; i < scene.obstacles.size(); ++i) {
    struct Check {
      const decltype(ok)& point;
      const decltype(ok_length)& length;
      bool operator()(const Cylinder& c) const {
        return point(c.center) && point(c.axis) && length(c.radius_m) && length(c.height_m);
      }
      bool operator()(const Box& b) const { return point(b.center) && point(b.size_m); }
      bool operator()(const Sphere& s) const { return point(s.center) && length(s.radius_m); }
      bool operator()(const Capsule& c) const {
        return point(c.a) && point(c.b) && length(c.radius_m);
      }
      bool operator()(const TriangleMesh& m) const {
        for (const auto& v : m.vertices)
          if (!point(v)) return false;
        return true;
      }
    };
    static const char* const kKinds[] = {"cylinder", "box", "sphere", "capsule", "mesh"};
    const Obstacle& o = scene.obstacles[i];
    if (!std::visit(Check{ok, ok_length}, o.shape))
      throw ConfigError(name + ": obstacle " + std::to_string(i) + " (" + kKinds[o.shape.index()] +
                        (o.source_line > 0 ? ", line " + std::to_string(o.source_line) : "") +
                        "): a point or length beyond +-4e6 m or not finite");
  }
}

}  // namespace

CollisionWorld::CollisionWorld(const Scene& scene) : fcl_(std::make_unique<Fcl>()) {
  // FCL's tree build faults and libccd asserts on coordinates near 1e300.
  check_limits(scene);
  obstacle_count_ = static_cast<int>(scene.obstacles.size());
  for (int i = 0; i < obstacle_count_; ++i) {
    const Obstacle& obstacle = scene.obstacles[i];
    const int line = obstacle.source_line;
    std::shared_ptr<fcl::CollisionGeometryd> geometry;
    fcl::Transform3d tf = fcl::Transform3d::Identity();
    BodyInfo info;
    info.source_line = line;
    Fcl::Solid solid;
    std::visit(
        [&](const auto& shape) {
          using T = std::decay_t<decltype(shape)>;
          if constexpr (std::is_same_v<T, Cylinder>) {
            require_positive(shape.radius_m, "radius_m", i, line);
            require_positive(shape.height_m, "height_m", i, line);
            require_positive(shape.axis.norm(), "axis length", i, line);
            geometry = std::make_shared<fcl::Cylinderd>(shape.radius_m, shape.height_m);
            tf = pose(z_onto(shape.axis.normalized()), shape.center);
            info.kind = "cylinder";
          } else if constexpr (std::is_same_v<T, Box>) {
            for (int k = 0; k < 3; ++k) require_positive(shape.size_m[k], "size_m", i, line);
            geometry = std::make_shared<fcl::Boxd>(shape.size_m);
            tf = pose(shape.orientation.normalized(), shape.center);
            info.kind = "box";
          } else if constexpr (std::is_same_v<T, Sphere>) {
            require_positive(shape.radius_m, "radius_m", i, line);
            geometry = std::make_shared<fcl::Sphered>(shape.radius_m);
            tf = pose(Eigen::Quaterniond::Identity(), shape.center);
            info.kind = "sphere";
          } else if constexpr (std::is_same_v<T, Capsule>) {
            require_positive(shape.radius_m, "radius_m", i, line);
            const Eigen::Vector3d axis = shape.b - shape.a;
            const double length = axis.norm();
            if (length < kDegenerateSegment_m) {
              geometry = std::make_shared<fcl::Sphered>(shape.radius_m);
              tf = pose(Eigen::Quaterniond::Identity(), shape.a);
            } else {
              geometry = std::make_shared<fcl::Capsuled>(shape.radius_m, length);
              tf = pose(z_onto(axis / length), 0.5 * (shape.a + shape.b));
            }
            info.kind = "capsule";
          } else {  // TriangleMesh, already in world coordinates
            if (shape.triangles.empty() || shape.vertices.empty())
              throw ConfigError(where(i, line) + ": mesh '" + shape.path + "' has no triangles");
            std::vector<fcl::Vector3d> vertices(shape.vertices.begin(), shape.vertices.end());
            std::vector<fcl::Triangle> triangles;
            triangles.reserve(shape.triangles.size());
            const int n = static_cast<int>(vertices.size());
            for (const auto& t : shape.triangles) {
              if (t.minCoeff() < 0 || t.maxCoeff() >= n)
                throw ConfigError(where(i, line) + ": mesh '" + shape.path +
                                  "' has a triangle with a vertex index outside 0.." +
                                  std::to_string(n - 1));
              triangles.emplace_back(t[0], t[1], t[2]);
            }
            auto model = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
            model->beginModel(static_cast<int>(triangles.size()), n);
            model->addSubModel(vertices, triangles);
            model->endModel();
            model->computeLocalAABB();
            geometry = model;
            info.kind = "mesh";
            info.is_mesh = true;
            if (is_closed(shape.triangles)) {
              solid.vertices = shape.vertices;
              solid.triangles = shape.triangles;
            }
          }
        },
        obstacle.shape);
    auto object = std::make_unique<fcl::CollisionObjectd>(geometry, tf);
    object->computeAABB();
    object->setUserData(reinterpret_cast<void*>(static_cast<std::intptr_t>(i + 1)));
    const fcl::AABBd& aabb = object->getAABB();
    info.box = Eigen::AlignedBox3d(aabb.min_, aabb.max_);
    bodies_.push_back(info);
    fcl_->objects.push_back(std::move(object));
    fcl_->solids.push_back(std::move(solid));
    fcl_->shapes.push_back(info.is_mesh ? Shape(Sphere{}) : obstacle.shape);
  }
  std::vector<fcl::CollisionObjectd*> raw;
  raw.reserve(fcl_->objects.size());
  for (auto& object : fcl_->objects) raw.push_back(object.get());
  fcl_->manager.registerObjects(raw);
  fcl_->manager.setup();

  has_ground_ = scene.ground_plane;
  ground_z_m_ = scene.ground_z_m;
  if (has_ground_) {
    BodyInfo ground;
    const double inf = std::numeric_limits<double>::infinity();
    ground.box = Eigen::AlignedBox3d(Eigen::Vector3d(-inf, -inf, -inf),
                                     Eigen::Vector3d(inf, inf, ground_z_m_));
    ground.kind = "ground";
    bodies_.push_back(ground);
  }
  fcl_->capsule_object.setUserData(nullptr);
  fcl_->sphere_object.setUserData(nullptr);
}

CollisionWorld::~CollisionWorld() = default;

const char* CollisionWorld::body_kind(int body) const { return bodies_[body].kind; }
int CollisionWorld::body_source_line(int body) const { return bodies_[body].source_line; }

void CollisionWorld::set_probe(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               double radius_m) {
  probe_a_ = a;
  probe_b_ = b;
  probe_radius_m_ = radius_m;
  const Eigen::Vector3d axis = b - a;
  const double length = axis.norm();
  if (length < kDegenerateSegment_m) {
    fcl_->probe_sphere->radius = radius_m;
    fcl_->probe_sphere->computeLocalAABB();
    fcl_->sphere_object.setTransform(pose(Eigen::Quaterniond::Identity(), a));
    fcl_->sphere_object.computeAABB();
    fcl_->probe = &fcl_->sphere_object;
  } else {
    fcl_->probe_capsule->radius = radius_m;
    fcl_->probe_capsule->lz = length;
    fcl_->probe_capsule->computeLocalAABB();
    fcl_->capsule_object.setTransform(pose(z_onto(axis / length), 0.5 * (a + b)));
    fcl_->capsule_object.computeAABB();
    fcl_->probe = &fcl_->capsule_object;
  }
}

// Maps FCL's nearest point on the probe's surface back to the vehicle centre on a->b.
SweptDistance CollisionWorld::finish(int body, double distance,
                                     const Eigen::Vector3d& nearest_on_probe) const {
  SweptDistance out;
  out.body = body;
  out.distance_m = distance;
  const Eigen::Vector3d axis = probe_b_ - probe_a_;
  const double length2 = axis.squaredNorm();
  out.fraction =
      length2 > 0.0 ? std::clamp((nearest_on_probe - probe_a_).dot(axis) / length2, 0.0, 1.0) : 0.0;
  out.center_m = probe_a_ + out.fraction * axis;
  return out;
}

SweptDistance CollisionWorld::ground_distance() const {
  SweptDistance out;
  out.body = body_count() - 1;
  const bool a_lower = probe_a_.z() <= probe_b_.z();
  out.fraction = a_lower ? 0.0 : 1.0;
  out.center_m = a_lower ? probe_a_ : probe_b_;
  out.distance_m = out.center_m.z() - ground_z_m_ - probe_radius_m_;
  return out;
}

SweptDistance CollisionWorld::probe_distance(int body) {
  if (body >= obstacle_count_) return ground_distance();
  fcl::DistanceResultd result;
  fcl::distance(fcl_->probe, fcl_->objects[body].get(), fcl_->request, result);
  double distance = result.min_distance;
  if (!bodies_[body].is_mesh) {
    if (distance > 0.0) return finish(body, distance, result.nearest_points[0]);
    // Overlap (FCL: -1). The vehicle is a sphere at every instant, so the swept signed
    // distance is the least signed distance of the sphere along the segment: the minimum
    // of the body's signed distance function on the segment, minus r.
    const Shape& shape = fcl_->shapes[body];
    const Eigen::Vector3d a = probe_a_;
    const Eigen::Vector3d ab = probe_b_ - probe_a_;
    double u = 0.0;
    const double depth =
        ab.squaredNorm() > 0.0
            ? minimise_on_segment(
                  [&](double t) { return point_signed_distance(shape, a + t * ab); }, &u)
            : point_signed_distance(shape, a);
    SweptDistance out;
    out.body = body;
    out.distance_m = std::min(depth - probe_radius_m_, 0.0);
    out.fraction = u;
    out.center_m = a + u * ab;
    return out;
  }
  {
    // FCL treats a mesh as a surface: its value on overlap is not a depth (0, or an
    // arbitrary negative number for a capsule): report touching. A probe that does not
    // touch the surface but lies in a closed mesh is wholly inside (both segment ends
    // are): its depth is the distance of its axis to the surface plus the radius.
    if (distance < 0.0) distance = 0.0;
    const Fcl::Solid& solid = fcl_->solids[body];
    if (distance > 0.0 && !solid.triangles.empty() && bodies_[body].box.contains(probe_a_) &&
        inside_solid(solid.vertices, solid.triangles, probe_a_))
      distance = -(distance + 2.0 * probe_radius_m_);
  }
  return finish(body, distance, result.nearest_points[0]);
}

SweptDistance CollisionWorld::swept_distance(int body, const Eigen::Vector3d& a,
                                             const Eigen::Vector3d& b, double radius_m) {
  set_probe(a, b, radius_m);
  return probe_distance(body);
}

SweptDistance CollisionWorld::swept_distance_to_scene(const Eigen::Vector3d& a,
                                                      const Eigen::Vector3d& b, double radius_m) {
  set_probe(a, b, radius_m);
  SceneQuery query;
  query.world = this;
  query.best.distance_m = std::numeric_limits<double>::infinity();
  query.best.body = -1;
  if (obstacle_count_ > 0) {
    // Distance broadphase: prunes by AABB distance against the best so far.
    fcl_->manager.distance(
        fcl_->probe, &query,
        [](fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* data, double& dist) {
          auto* q = static_cast<SceneQuery*>(data);
          const std::intptr_t tag = std::max(tag_of(o1), tag_of(o2));
          const SweptDistance d = q->world->probe_distance(static_cast<int>(tag - 1));
          if (d.distance_m < q->best.distance_m) q->best = d;
          dist = std::max(q->best.distance_m, 0.0);
          return false;
        });
    // On overlap the distance pass may stop at the first contact; every body that
    // overlaps the vehicle overlaps its AABB, so a collide pass finds the deepest.
    if (query.best.distance_m <= 0.0) {
      fcl_->manager.collide(fcl_->probe, &query,
                            [](fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* data) {
                              auto* q = static_cast<SceneQuery*>(data);
                              const std::intptr_t tag = std::max(tag_of(o1), tag_of(o2));
                              const SweptDistance d =
                                  q->world->probe_distance(static_cast<int>(tag - 1));
                              if (d.distance_m < q->best.distance_m) q->best = d;
                              return false;
                            });
    }
  }
  if (has_ground_) {
    const SweptDistance g = ground_distance();
    if (g.distance_m < query.best.distance_m) query.best = g;
  }
  return query.best;
}

double CollisionWorld::swept_distance_lower_bound(int body, const Eigen::Vector3d& a,
                                                  const Eigen::Vector3d& b, double radius_m) const {
  if (body >= obstacle_count_) return std::min(a.z(), b.z()) - ground_z_m_ - radius_m;
  const Eigen::AlignedBox3d segment_box(a.cwiseMin(b), a.cwiseMax(b));
  return segment_box.exteriorDistance(bodies_[body].box) - radius_m;
}

}  // namespace kestrel::models
