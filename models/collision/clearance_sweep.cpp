#include "models/collision/clearance_sweep.hpp"

#include <algorithm>
#include <limits>

#include "executive/base/error.hpp"

namespace kestrel::models {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
// Slack on the lower-bound test: a body is re-queried a hair early rather than late.
constexpr double kSlack_m = 1e-9;

bool later(const auto& x, const auto& y) { return x.trigger_m > y.trigger_m; }  // min-heap
}  // namespace

ClearanceSweep::ClearanceSweep(CollisionWorld& world, double radius_m, int closest_count)
    : world_(world), radius_m_(radius_m), closest_count_(closest_count) {
  if (!(radius_m >= 0.0))
    throw ConfigError("vehicle radius must be >= 0 (got " + std::to_string(radius_m) + ")");
  if (closest_count < 1) throw ConfigError("closest_count must be >= 1");
  const std::size_t n = static_cast<std::size_t>(world.body_count());
  base_m_.resize(n);
  best_.resize(n);
  top_.resize(static_cast<std::size_t>(closest_count) + 1);
  heap_.reserve(n);
  popped_.reserve(n);
  order_.resize(n);
  contacts_.resize(n);
  reset();
}

void ClearanceSweep::reset() {
  samples_ = 0;
  arc_length_m_ = 0.0;
  top_count_ = 0;
  queries_ = 0;
  heap_.clear();
  for (std::size_t i = 0; i < best_.size(); ++i) {
    best_[i] = BodyApproach{};
    best_[i].body = static_cast<int>(i);
    best_[i].distance_m = kInf;
  }
}

// The distance below which a new exact value for `body` could change an answer: any
// contact (<= 0), its own closest approach, or a place among the closest_count nearest.
double ClearanceSweep::need(int body) const {
  const double kth = top_count_ == closest_count_ ? best_[top_[top_count_ - 1]].distance_m : kInf;
  return std::max(0.0, std::min(best_[body].distance_m, kth));
}

void ClearanceSweep::update_top(int body) {
  int at = -1;
  for (int k = 0; k < top_count_; ++k)
    if (top_[k] == body) at = k;
  if (at < 0) {
    if (top_count_ < closest_count_) {
      at = top_count_++;
    } else if (best_[body].distance_m < best_[top_[top_count_ - 1]].distance_m) {
      at = top_count_ - 1;
    } else {
      return;
    }
    top_[at] = body;
  }
  // best only decreases: bubble towards the front.
  while (at > 0 && best_[top_[at]].distance_m < best_[top_[at - 1]].distance_m) {
    std::swap(top_[at], top_[at - 1]);
    --at;
  }
}

void ClearanceSweep::evaluate(int body, SweepStep& step) {
  const SweptDistance d = world_.probe_distance(body);
  ++queries_;
  ++step.queries;
  base_m_[body] = d.distance_m + arc_length_m_;
  if (d.distance_m <= 0.0) {
    contacts_[step.contact_count++] = d;
    if (!step.contact || d.distance_m < step.deepest.distance_m) step.deepest = d;
    step.contact = true;
  }
  if (d.distance_m < best_[body].distance_m) {
    BodyApproach& b = best_[body];
    b.distance_m = d.distance_m;
    b.sample = samples_ - 1;
    b.fraction = d.fraction;
    b.center_m = d.center_m;
    update_top(body);
  }
}

void ClearanceSweep::push(int body) {
  heap_.push_back({base_m_[body] - need(body) - kSlack_m, body});
  std::push_heap(heap_.begin(), heap_.end(),
                 [](const HeapEntry& x, const HeapEntry& y) { return later(x, y); });
}

SweepStep ClearanceSweep::add_sample(const Eigen::Vector3d& position_m) {
  SweepStep step;
  step.contacts = contacts_.data();
  const Eigen::Vector3d from = samples_ == 0 ? position_m : previous_;
  arc_length_m_ += (position_m - from).norm();
  ++samples_;
  world_.set_probe(from, position_m, radius_m_);
  const auto heap_order = [](const HeapEntry& x, const HeapEntry& y) { return later(x, y); };

  if (samples_ == 1) {
    // Rank bodies by their bounding-box bound and query nearest first, so the
    // closest_count-th best is known early and far bodies are skipped.
    const int n = world_.body_count();
    for (int i = 0; i < n; ++i) {
      order_[i] = i;
      base_m_[i] = world_.swept_distance_lower_bound(i, from, position_m, radius_m_);
    }
    std::sort(order_.begin(), order_.end(), [&](int x, int y) { return base_m_[x] < base_m_[y]; });
    for (int i : order_) {
      if (base_m_[i] < need(i) + kSlack_m) evaluate(i, step);
      push(i);
    }
  } else {
    popped_.clear();
    while (!heap_.empty() && heap_.front().trigger_m < arc_length_m_) {
      std::pop_heap(heap_.begin(), heap_.end(), heap_order);
      const int body = heap_.back().body;
      heap_.pop_back();
      if (base_m_[body] - arc_length_m_ < need(body) + kSlack_m) evaluate(body, step);
      popped_.push_back(body);
    }
    for (int body : popped_) push(body);
  }
  previous_ = position_m;
  return step;
}

double first_contact_fraction(CollisionWorld& world, int body, const Eigen::Vector3d& a,
                              const Eigen::Vector3d& b, double radius_m) {
  if (world.swept_distance(body, a, a, radius_m).distance_m <= 0.0) return 0.0;
  double lo = 0.0;  // free
  double hi = 1.0;  // touching
  for (int i = 0; i < 50 && hi - lo > 1e-12; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (world.swept_distance(body, a, a + mid * (b - a), radius_m).distance_m <= 0.0)
      hi = mid;
    else
      lo = mid;
  }
  return hi;
}

}  // namespace kestrel::models
