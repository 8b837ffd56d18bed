#pragma once
// One fuzz target = one reader fed arbitrary bytes. A ConfigError is the expected answer
// to bad input; anything else (another exception, a crash, a sanitizer report, a hang)
// is a bug. The same source builds as a libFuzzer target (`make fuzz`, clang, ASan +
// UBSan) and, with replay_main.cpp, as a plain program that runs each corpus file and a
// fixed number of mutations of it (`make test`, ctest label fuzz).
#include <cstddef>
#include <cstdint>
#include <string>

#include "executive/base/error.hpp"

// Runs f(text) and swallows only ConfigError.
template <typename F>
int kestrel_fuzz_one(const std::uint8_t* data, std::size_t size, F&& f) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    f(text);
  } catch (const kestrel::ConfigError&) {}
  return 0;
}
