#pragma once
// Sweeps the vehicle sphere along a path, sample by sample, and keeps the exact answers
// `kestrel verify` and the collision monitor need, without asking FCL about every body at
// every sample:
//   - every contact: each segment (previous sample -> this sample, a capsule) whose signed
//     distance to some body is <= 0, with the bodies in contact;
//   - the signed minimum clearance over the path, where and on which body;
//   - the closest approach of the path to each of the `closest_count` nearest bodies.
//
// How (a kinetic broadphase over time): the signed distance of the swept capsule to a
// body changes by at most the path length travelled (1-Lipschitz), so after an exact FCL
// query gave d at arc length s, the body cannot come closer than d - (s_now - s). A body
// is queried again only when that lower bound drops below what could still change an
// answer: max(0, min(its own best, the closest_count-th best)). A min-heap keyed by the arc
// length at which that happens holds the bodies; per sample only the popped ones are
// queried. Bodies are first ranked by their bounding-box distance. Exactness argument
// and measurements: docs/verify.md.
//
// Allocation: everything is reserved in the constructor; add_sample() itself does not
// allocate, but the FCL distance queries it makes do (internally).
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "models/collision/collision_world.hpp"

namespace kestrel::models {

// The closest the path came to one body.
struct BodyApproach {
  int body = -1;
  double distance_m = 0.0;   // signed; <= 0 contact
  std::int64_t sample = -1;  // the segment ends at this sample (0: the first sample alone)
  double fraction = 0.0;     // along the segment, 0 = previous sample, 1 = `sample`
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();  // vehicle centre there
};

struct SweepStep {
  bool contact = false;
  int contact_count = 0;                    // bodies in contact on this segment
  const SweptDistance* contacts = nullptr;  // [contact_count], valid until the next add_sample
  SweptDistance deepest;                    // the most negative of them (when contact)
  int queries = 0;                          // exact FCL queries this step
};

class ClearanceSweep {
 public:
  // `world` must outlive the sweep. closest_count >= 1.
  ClearanceSweep(CollisionWorld& world, double radius_m, int closest_count = 5);

  // Forgets the path; keeps the allocations.
  void reset();
  // Adds the next sample (the vehicle centre) and checks the segment from the previous one.
  SweepStep add_sample(const Eigen::Vector3d& position_m);

  std::int64_t sample_count() const { return samples_; }
  double path_length_m() const { return arc_length_m_; }
  double radius_m() const { return radius_m_; }
  // False while no body exists (an empty scene without ground).
  bool has_minimum() const { return top_count_ > 0; }
  // The signed minimum clearance so far (== closest(0)).
  const BodyApproach& minimum() const { return best_[top_[0]]; }
  // The bodies the path came closest to, nearest first; k < closest_size().
  int closest_size() const { return top_count_; }
  const BodyApproach& closest(int k) const { return best_[top_[k]]; }
  std::int64_t queries() const { return queries_; }

 private:
  struct HeapEntry {
    double trigger_m;  // arc length from which the body must be re-queried
    int body;
  };
  double need(int body) const;
  void evaluate(int body, SweepStep& step);
  void update_top(int body);
  void push(int body);

  CollisionWorld& world_;
  double radius_m_;
  int closest_count_;
  std::int64_t samples_ = 0;
  double arc_length_m_ = 0.0;
  Eigen::Vector3d previous_ = Eigen::Vector3d::Zero();

  std::vector<double> base_m_;      // per body: last exact distance + arc length then
  std::vector<BodyApproach> best_;  // per body: closest approach so far
  std::vector<int> top_;            // closest_count_ bodies with the smallest best
  int top_count_ = 0;
  std::vector<HeapEntry> heap_;  // min-heap on trigger_m
  std::vector<int> popped_;
  std::vector<int> order_;  // ranking at the first sample
  std::vector<SweptDistance> contacts_;
  std::int64_t queries_ = 0;
};

// Where on the segment a -> b the vehicle first touches `body`: the smallest u in [0, 1]
// with the capsule a -> a + u (b - a) in contact (it only grows with u, so bisection is
// exact for linear motion; ~40 FCL queries). Requires contact at u = 1.
double first_contact_fraction(CollisionWorld& world, int body, const Eigen::Vector3d& a,
                              const Eigen::Vector3d& b, double radius_m);

}  // namespace kestrel::models
