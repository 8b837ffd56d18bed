// The SDF world reader (tree includes as stand-in cylinders).
#include "models/scene/import.hpp"
#include "tests/fuzz/fuzz_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return kestrel_fuzz_one(data, size, [](const std::string& text) {
    const kestrel::models::Scene s = kestrel::models::parse_sdf(text, "fuzz.sdf");
    (void)s;
  });
}
