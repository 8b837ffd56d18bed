#pragma once
// The message the two example modules exchange. Both modules include this header, so both
// see the same C++ type under the same message name (keep it out of an anonymous
// namespace: a channel between two modules checks that the types match).
#include <cstdint>

#include "executive/ports.hpp"

namespace example {

struct Tick {
  std::int64_t job_index = 0;  // the producing job's k
  std::int64_t value = 0;      // step * k
};

}  // namespace example

KESTREL_MESSAGE(example::Tick, "example.Tick");
