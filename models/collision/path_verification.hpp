#pragma once
// Collision verification of a whole logged path (what `kestrel verify` reports): the
// vehicle sphere swept sample to sample as capsules against a CollisionWorld.
//
// Times are integer nanoseconds as in the trajectory file; reported times are seconds in
// the file's clock (t_s) and since the first sample (t_rel_s). Contact instants inside a
// segment are found by bisection on the growing capsule (exact for linear motion, to
// ~1e-12 of the segment).
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "models/collision/clearance_sweep.hpp"
#include "models/collision/collision_world.hpp"

namespace kestrel::models {

// A place on the path, with its time.
struct PathPoint {
  std::int64_t sample = -1;  // the segment ends at this sample
  double fraction = 0.0;     // 0 = previous sample, 1 = `sample`
  double t_s = 0.0;          // file clock
  double t_rel_s = 0.0;      // since the first sample
  std::int64_t t_ns = 0;     // the same two, rounded to the nanosecond (for display)
  std::int64_t t_rel_ns = 0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
};

// A run of consecutive segments in contact.
struct ContactInterval {
  PathPoint begin;      // first instant of contact
  PathPoint end;        // last instant of contact
  int first_body = -1;  // the body touched first
  int deepest_body = -1;
  double deepest_m = 0.0;  // most negative signed distance in the interval
  int body_count = 0;      // distinct bodies touched in it
};

struct Approach {
  int body = -1;
  double distance_m = 0.0;  // signed
  PathPoint where;
};

struct PathVerification {
  double radius_m = 0.0;
  std::int64_t samples = 0;
  double duration_s = 0.0;
  double path_length_m = 0.0;
  bool has_minimum = false;               // false for a scene without bodies
  Approach minimum;                       // signed minimum clearance
  std::vector<Approach> closest;          // nearest bodies, nearest first
  std::vector<ContactInterval> contacts;  // in time order; empty = clean
  std::int64_t fcl_queries = 0;           // exact distance queries made
  bool clean() const { return contacts.empty(); }
};

// The most nearest obstacles a report lists (`kestrel verify --closest`).
constexpr int kMaxClosest = 1000;

// t_ns strictly increasing, spanning <= kMaxSpanS, same length as positions (>= 1), each
// within +-kMaxCoordinateM (executive/base/input_limits.hpp); radius in [0, 1e6] m;
// closest_count in [1, kMaxClosest]. ConfigError otherwise.
PathVerification verify_path(CollisionWorld& world, const std::vector<std::int64_t>& t_ns,
                             const std::vector<Eigen::Vector3d>& positions_m, double radius_m,
                             int closest_count = 5);

}  // namespace kestrel::models
