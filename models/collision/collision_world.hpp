#pragma once
// The scene as FCL collision geometry, and the distance queries `kestrel verify` and the
// collision monitor ask of it.
//
// Every scene obstacle becomes one FCL object with an exact primitive (fcl::Cylinder with
// its axis, fcl::Box with its orientation, fcl::Sphere, fcl::Capsule) or, for a triangle
// mesh, an fcl::BVHModel<OBBRSS>. They are called "bodies" here; the ground plane (when
// the scene has one) is one more body, the last, handled analytically (z <= ground_z_m is
// solid), because FCL's GJK cannot take an unbounded half-space.
//
// The vehicle is a sphere of radius r. Moving linearly from a to b between two samples it
// sweeps a capsule (segment a-b, radius r): the swept distance below is the FCL signed
// distance between that capsule and a body, so a contact anywhere between the samples is
// seen, and the query is exact for linear motion (a zero-length segment is a sphere).
//
// Signed distance: > 0 clearance, <= 0 contact. Clear of a body it is FCL's GJK distance
// (capsule to body). In contact it is the least signed distance of the vehicle sphere
// along the segment (the deepest its centre got, minus r), from the primitive's closed-
// form signed distance: FCL 0.7's own signed distance (enable_signed_distance, EPA via
// libccd) aborts on an internal assertion for some capsule/cylinder overlaps (FCL issues
// #322, #578), so it is not used; without it FCL reports -1 on any overlap. FCL treats meshes as
// surfaces: a probe touching the surface reports 0 (depth unknown); a probe wholly inside a closed
// (watertight) mesh reports minus its depth (ray parity test), for a capsule a lower bound on it
// (the depth of its shallowest point); an open mesh is a surface only, so its "inside" is free
// space.
//
// Not thread-safe: queries reuse one probe object. Use one CollisionWorld per thread.
// FCL's distance queries allocate internally (GJK/EPA simplices, BVH traversal nodes);
// nothing here is real-time safe in the strict sense (see docs/verify.md for the cost).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "models/scene/scene.hpp"

namespace kestrel::models {

constexpr int kGroundSceneIndex = -1;

struct SweptDistance {
  double distance_m = 0.0;  // signed; <= 0 contact
  int body = -1;            // which body (see CollisionWorld::body_*)
  double fraction = 0.0;    // where on a->b the vehicle centre is closest (0 = a)
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();  // that vehicle centre
};

class CollisionWorld {
 public:
  // Builds the FCL objects and the DynamicAABBTree broadphase manager. Throws ConfigError
  // for geometry FCL cannot take (a mesh without triangles, non-positive sizes).
  explicit CollisionWorld(const Scene& scene);
  ~CollisionWorld();
  CollisionWorld(const CollisionWorld&) = delete;
  CollisionWorld& operator=(const CollisionWorld&) = delete;

  // Scene obstacles, in scene order, then the ground (when present).
  int body_count() const { return static_cast<int>(bodies_.size()); }
  int obstacle_count() const { return obstacle_count_; }
  bool has_ground() const { return has_ground_; }
  // Index in Scene::obstacles, or kGroundSceneIndex for the ground body.
  int body_scene_index(int body) const { return body < obstacle_count_ ? body : kGroundSceneIndex; }
  const char* body_kind(
      int body) const;  // "cylinder", "box", "sphere", "capsule", "mesh", "ground"
  int body_source_line(int body) const;
  const Eigen::AlignedBox3d& body_box(int body) const { return bodies_[body].box; }

  // Signed distance between the capsule a->b (radius r) and one body: exact (FCL).
  SweptDistance swept_distance(int body, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               double radius_m);
  // The same against the whole scene through the broadphase manager (DynamicAABBTree
  // distance, then a collide pass when overlapping so the deepest contact is found).
  SweptDistance swept_distance_to_scene(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                        double radius_m);
  // A cheap lower bound on swept_distance(body, ...) from the bounding boxes.
  double swept_distance_lower_bound(int body, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                    double radius_m) const;

  // The probe API used by ClearanceSweep: set the capsule once per segment, then ask many
  // bodies (saves rebuilding the probe's transform per body).
  void set_probe(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius_m);
  SweptDistance probe_distance(int body);

 private:
  struct Fcl;  // FCL objects (kept out of this header)
  struct BodyInfo {
    Eigen::AlignedBox3d box;
    const char* kind = "";
    int source_line = 0;
    bool is_mesh = false;
  };
  SweptDistance ground_distance() const;
  SweptDistance finish(int body, double distance, const Eigen::Vector3d& nearest_on_probe) const;

  std::vector<BodyInfo> bodies_;
  int obstacle_count_ = 0;
  bool has_ground_ = false;
  double ground_z_m_ = 0.0;
  Eigen::Vector3d probe_a_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d probe_b_ = Eigen::Vector3d::Zero();
  double probe_radius_m_ = 0.0;
  std::unique_ptr<Fcl> fcl_;
};

}  // namespace kestrel::models
