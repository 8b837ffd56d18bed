#pragma once
// A small, fully specified random generator (xoshiro256**, seeded by splitmix64) with its
// own uniform / normal / Poisson draws. The standard library's distributions are
// implementation-defined, so a scene generated on another compiler or libstdc++ version
// would differ; these give the same numbers everywhere, so one seed = one scene file.
// Header-only, allocation-free: also used on the camera's real-time path.
#include <cmath>
#include <cstdint>

namespace kestrel {

class Random {
 public:
  explicit Random(std::uint64_t seed) {
    std::uint64_t x = seed;
    for (auto& s : state_) s = splitmix64(x);
  }

  std::uint64_t next_u64() {
    const std::uint64_t result = rotl(state_[1] * 5, 7) * 9;
    const std::uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Standard normal by Box-Muller (one of the pair is discarded: simple and stateless).
  double normal() {
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }
  // Poisson(mean) by counting unit-rate exponential arrivals before `mean`: exact, and
  // O(mean), which is fine for scene sizes (hundreds of trees).
  std::int64_t poisson(double mean) {
    std::int64_t count = 0;
    double t = -std::log(1.0 - uniform());
    while (t < mean) {
      ++count;
      t += -std::log(1.0 - uniform());
    }
    return count;
  }

  // Derives an independent stream from a base seed and a label (e.g. "camera").
  static std::uint64_t derive(std::uint64_t seed, const char* label) {
    std::uint64_t h = 1469598103934665603ull;  // FNV-1a of the label
    for (const char* c = label; *c; ++c)
      h = (h ^ static_cast<unsigned char>(*c)) * 1099511628211ull;
    std::uint64_t x = seed ^ h;
    return splitmix64(x);
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static std::uint64_t splitmix64(std::uint64_t& x) {
    std::uint64_t z = (x += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  std::uint64_t state_[4];
};

}  // namespace kestrel
