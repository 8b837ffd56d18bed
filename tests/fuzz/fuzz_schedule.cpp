// The schedule reader (tasks, channels, realtime, shared_params).
#include "executive/schedule.hpp"
#include "tests/fuzz/fuzz_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return kestrel_fuzz_one(data, size, [](const std::string& text) {
    const kestrel::Schedule s = kestrel::parse_schedule(text, "fuzz_schedule.yaml");
    for (const auto& t : s.tasks) t.params.dump();
  });
}
