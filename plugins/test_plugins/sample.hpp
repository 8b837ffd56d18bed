#pragma once
// The message type of the executive's test plugins (plugins/test_plugins/): a small
// value with enough fields to tell values, jobs and times apart in a checksum.
#include <cstdint>

#include "executive/base/time.hpp"
#include "executive/ports.hpp"

namespace kestrel::test_plugins {

struct Sample {
  std::int64_t sequence = 0;   // 0, 1, 2, ... per producer
  std::int64_t job_index = 0;  // the producing job's k
  Nanoseconds release_ns = 0;  // the producing job's release
  std::uint64_t payload = 0;   // the counting value or a deterministic pseudo-random word
};

// Hash helpers shared by the test plugins: FNV-1a over 64-bit words.
constexpr std::uint64_t kFnvOffset = 1469598103934665603ull;
constexpr std::uint64_t fnv1a_word(std::uint64_t h, std::uint64_t word) {
  for (int i = 0; i < 8; ++i) {
    h ^= (word >> (8 * i)) & 0xff;
    h *= 1099511628211ull;
  }
  return h;
}
constexpr std::uint64_t hash_sample(std::uint64_t h, const Sample& s) {
  h = fnv1a_word(h, static_cast<std::uint64_t>(s.sequence));
  h = fnv1a_word(h, static_cast<std::uint64_t>(s.job_index));
  h = fnv1a_word(h, static_cast<std::uint64_t>(s.release_ns));
  return fnv1a_word(h, s.payload);
}

// SplitMix64: the deterministic pseudo-random payload.
constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

}  // namespace kestrel::test_plugins

KESTREL_MESSAGE(kestrel::test_plugins::Sample, "kestrel.test.Sample");
