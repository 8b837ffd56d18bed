#include "models/collision/path_verification.hpp"

#include <algorithm>
#include <cmath>

#include "executive/base/error.hpp"
#include "executive/base/input_limits.hpp"

namespace kestrel::models {

PathVerification verify_path(CollisionWorld& world, const std::vector<std::int64_t>& t_ns,
                             const std::vector<Eigen::Vector3d>& positions_m, double radius_m,
                             int closest_count) {
  if (t_ns.size() != positions_m.size())
    throw ConfigError("verify_path: times and positions differ in length");
  if (t_ns.empty()) throw ConfigError("verify_path: empty path");
  for (std::size_t i = 1; i < t_ns.size(); ++i)
    if (t_ns[i] <= t_ns[i - 1])
      throw ConfigError("verify_path: time does not increase at sample " + std::to_string(i));
  std::int64_t span_ns = 0;
  if (__builtin_sub_overflow(t_ns.back(), t_ns.front(), &span_ns) ||
      static_cast<double>(span_ns) > kMaxSpanS * 1e9)
    throw ConfigError("verify_path: the path spans more than 1e7 s");
  for (std::size_t i = 0; i < positions_m.size(); ++i)
    if (!(positions_m[i].cwiseAbs().maxCoeff() <= kMaxCoordinateM))
      throw ConfigError("verify_path: sample " + std::to_string(i) +
                        " lies beyond +-1e6 m (or is not finite)");
  if (!(radius_m >= 0 && radius_m <= kMaxLengthM))
    throw ConfigError("verify_path: radius must be in [0, 1e6] m");
  if (closest_count < 0 || closest_count > kMaxClosest)
    throw ConfigError("verify_path: closest count must be in [0, " + std::to_string(kMaxClosest) +
                      "]");

  const std::int64_t t0 = t_ns.front();
  const auto point_at = [&](std::int64_t sample, double fraction) {
    PathPoint p;
    p.sample = sample;
    p.fraction = fraction;
    const std::size_t k = static_cast<std::size_t>(sample);
    const std::size_t prev = k == 0 ? 0 : k - 1;
    const double dt_ns = static_cast<double>(t_ns[k] - t_ns[prev]);
    p.t_rel_s = 1e-9 * (static_cast<double>(t_ns[prev] - t0) + fraction * dt_ns);
    p.t_s = 1e-9 * static_cast<double>(t0) + p.t_rel_s;
    // Rounded as the collision monitor rounds its contact instant, so both show alike.
    p.t_rel_ns = (t_ns[prev] - t0) + static_cast<std::int64_t>(std::llround(fraction * dt_ns));
    p.t_ns = t0 + p.t_rel_ns;
    p.position_m = positions_m[prev] + fraction * (positions_m[k] - positions_m[prev]);
    return p;
  };

  PathVerification out;
  out.radius_m = radius_m;
  out.samples = static_cast<std::int64_t>(positions_m.size());
  out.duration_s = 1e-9 * static_cast<double>(t_ns.back() - t0);

  ClearanceSweep sweep(world, radius_m, closest_count);
  bool in_contact = false;
  std::vector<int> touched;      // distinct bodies of the open interval
  std::vector<int> last_bodies;  // bodies in contact on the interval's last segment
  ContactInterval open;

  const auto close_interval = [&](std::int64_t last_sample) {
    // The last instant of contact lies on the last contact segment: walk back from its end.
    const std::size_t k = static_cast<std::size_t>(last_sample);
    const std::size_t prev = k == 0 ? 0 : k - 1;
    double latest = 0.0;
    for (int body : last_bodies)
      latest = std::max(latest, 1.0 - first_contact_fraction(world, body, positions_m[k],
                                                             positions_m[prev], radius_m));
    open.end = point_at(last_sample, k == 0 ? 0.0 : latest);
    open.body_count = static_cast<int>(touched.size());
    out.contacts.push_back(open);
    in_contact = false;
  };

  for (std::size_t k = 0; k < positions_m.size(); ++k) {
    const SweepStep step = sweep.add_sample(positions_m[k]);
    if (!step.contact) {
      if (in_contact) close_interval(static_cast<std::int64_t>(k) - 1);
      continue;
    }
    // Copy what the step points at: the refinements below reuse the world's probe.
    std::vector<SweptDistance> contacts(step.contacts, step.contacts + step.contact_count);
    if (!in_contact) {
      in_contact = true;
      touched.clear();
      open = ContactInterval{};
      const std::size_t prev = k == 0 ? 0 : k - 1;
      double earliest = 1.0;
      for (const SweptDistance& c : contacts) {
        const double u = k == 0 ? 0.0
                                : first_contact_fraction(world, c.body, positions_m[prev],
                                                         positions_m[k], radius_m);
        if (u < earliest || open.first_body < 0) {
          earliest = u;
          open.first_body = c.body;
        }
      }
      open.begin = point_at(static_cast<std::int64_t>(k), earliest);
      open.deepest_m = step.deepest.distance_m;
      open.deepest_body = step.deepest.body;
    }
    if (step.deepest.distance_m < open.deepest_m) {
      open.deepest_m = step.deepest.distance_m;
      open.deepest_body = step.deepest.body;
    }
    last_bodies.clear();
    for (const SweptDistance& c : contacts) {
      last_bodies.push_back(c.body);
      if (std::find(touched.begin(), touched.end(), c.body) == touched.end())
        touched.push_back(c.body);
    }
  }
  if (in_contact) close_interval(out.samples - 1);

  out.path_length_m = sweep.path_length_m();
  out.fcl_queries = sweep.queries();
  out.has_minimum = sweep.has_minimum();
  for (int i = 0; i < sweep.closest_size(); ++i) {
    const BodyApproach& b = sweep.closest(i);
    Approach a;
    a.body = b.body;
    a.distance_m = b.distance_m;
    a.where = point_at(b.sample, b.sample == 0 ? 0.0 : b.fraction);
    a.where.position_m = b.center_m;
    out.closest.push_back(a);
  }
  if (out.has_minimum) out.minimum = out.closest.front();
  return out;
}

}  // namespace kestrel::models
